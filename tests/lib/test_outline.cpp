#include <doctest/doctest.h>

#include <cmath>

#include "turnstyle/mesh/repair.h"
#include "turnstyle/shape/outline.h"
#include "turnstyle/synth/synthetic.h"
#include "support/curve_gap.h"

using namespace turnstyle;
using turnstyle::test::hausdorff;

namespace {

/// A chess-like profile (radius, height) from the bottom axis point to the top one: a wide flat
/// base, a stem, a mushroom collar whose underside droops below its root (an overhang), a ball.
std::vector<synth::ProfilePoint> collar_profile() {
  std::vector<synth::ProfilePoint> p = {{0.0, 0.0}, {1.0, 0.0}, {1.0, 0.15}, {0.75, 0.25}, {0.45, 0.35},
                                        {0.35, 0.6}, {0.33, 1.0}, {0.7, 0.88}, {0.74, 0.95}, {0.6, 1.05}, {0.3, 1.1}};
  for (int i = 0; i <= 16; ++i) {  // the ball: radius 0.26 around (0, 1.33), from −60° to the pole
    const double a = (-60.0 + 150.0 * i / 16) * M_PI / 180;
    p.push_back({0.26 * std::cos(a), 1.33 + 0.26 * std::sin(a)});
  }
  p.back().radius = 0.0;
  return p;
}

Curve truth_unit_height(const std::vector<synth::ProfilePoint>& p) {
  const double top = p.back().height;
  Curve c(static_cast<Eigen::Index>(p.size()), 2);
  for (std::size_t i = 0; i < p.size(); ++i) c.row(static_cast<Eigen::Index>(i)) << p[i].radius / top, p[i].height / top;
  return c;
}

/// A low-poly n-sided prism around the y axis, as game and 3D-printing exports make them:
/// circumradius r from height h0 to h1, its caps fans from their first rim vertex (no centre
/// vertex), appended to `mesh` as a separate component.
void append_prism(Mesh& mesh, int n, double r, double h0, double h1) {
  const auto base = static_cast<std::int32_t>(mesh.num_vertices());
  Positions p(mesh.num_vertices() + 2 * n, 3);
  p.topRows(mesh.num_vertices()) = mesh.positions;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * M_PI * i / n;
    p.row(base + i) << r * std::cos(a), h0, r * std::sin(a);
    p.row(base + n + i) << r * std::cos(a), h1, r * std::sin(a);
  }
  std::vector<Eigen::Vector3i> faces;
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1) % n;
    faces.emplace_back(base + i, base + n + i, base + j);
    faces.emplace_back(base + j, base + n + i, base + n + j);
  }
  for (int i = 1; i + 1 < n; ++i) {
    faces.emplace_back(base, base + i + 1, base + i);
    faces.emplace_back(base + n, base + n + i, base + n + i + 1);
  }
  Triangles t(mesh.num_faces() + static_cast<Eigen::Index>(faces.size()), 3);
  t.topRows(mesh.num_faces()) = mesh.triangles;
  for (std::size_t f = 0; f < faces.size(); ++f) t.row(mesh.num_faces() + static_cast<Eigen::Index>(f)) = faces[f].transpose();
  mesh.positions = std::move(p);
  mesh.triangles = std::move(t);
}

}  // namespace

TEST_CASE("a low-poly piece of separate parts: the outline is their silhouette, caps without a centre vertex included") {
  // Two octagonal prisms stacked, each its own component, caps fanned from a rim vertex: the
  // (height, radius) image of a cap triangle reaches the axis although its vertices all sit on
  // the rim. Mapping vertices alone would leave the caps out, and the trace would run along the
  // axis between the parts. Truth: the circumradius at every height, 1.0 below 0.4, 0.5 above.
  Mesh mesh;
  append_prism(mesh, 8, 1.0, 0.0, 0.4);
  append_prism(mesh, 8, 0.5, 0.4, 1.0);
  SymmetryAxis axis;
  axis.point = Eigen::Vector3d::Zero();
  axis.direction = Eigen::Vector3d::UnitY();
  axis.height = 1.0;
  OutlineOptions options;
  options.samples = 400;
  auto curve = outline_curve(mesh, axis, options);
  REQUIRE(curve.ok());
  const double px = 1.0 / options.raster;
  int checked = 0;
  for (Eigen::Index i = 0; i < curve->rows(); ++i) {
    const double r = (*curve)(i, 0), h = (*curve)(i, 1);
    if (h > 0.05 && h < 0.35) {
      CHECK(r == doctest::Approx(1.0).epsilon(8 * px));
      ++checked;
    }
    if (h > 0.45 && h < 0.95) {
      CHECK(r == doctest::Approx(0.5).epsilon(16 * px));
      ++checked;
    }
  }
  CHECK(checked > 100);
  // The step between the parts is drawn, not a dip to the axis: every point off the ends lies
  // at least the upper part's radius out.
  for (Eigen::Index i = 1; i + 1 < curve->rows(); ++i) {
    const double h = (*curve)(i, 1);
    if (h > 0.02 && h < 0.98) CHECK((*curve)(i, 0) > 0.45);
  }
}

TEST_CASE("a posed, scaled, noisy surface of revolution: axis within 1°, outline within 1 % of height, overhang kept") {
  const auto profile = collar_profile();
  const Mesh piece = synth::revolution_surface(profile, 96, 400);
  const Curve truth = truth_unit_height(profile);
  for (std::uint64_t seed : {3, 4, 5}) {
    CAPTURE(seed);
    const auto pose = synth::random_similarity(seed, 20.0, 0.2, 5.0);
    const double height = 1.59 * pose.scale;
    const Mesh scan = synth::add_vertex_noise(synth::transform_mesh(piece, pose), 5e-4 * height, seed);
    auto o = outline(scan);
    REQUIRE(o.ok());
    const Eigen::Vector3d true_axis = pose.rotation * Eigen::Vector3d::UnitZ();
    CHECK(o->axis.direction.dot(true_axis) > std::cos(M_PI / 180));  // oriented base → top
    CHECK(o->axis.height == doctest::Approx(height).epsilon(0.01));
    CHECK((o->axis.point - pose.translation).norm() < 0.01 * height);
    CHECK(o->axis.symmetry_score > 0.8);
    CHECK(o->curve.rows() == 256);
    CHECK(hausdorff(o->curve, truth) < 0.01);
    // The overhang: the curve climbs to the collar root, then comes down under the collar.
    double highest = 0, drop = 0;
    for (Eigen::Index i = 0; i < o->curve.rows(); ++i) {
      highest = std::max(highest, o->curve(i, 1));
      drop = std::max(drop, highest - o->curve(i, 1));
    }
    CHECK(drop > 0.05);
  }
}

TEST_CASE("the outline survives small holes and a missing base") {
  const auto profile = collar_profile();
  Mesh piece = synth::revolution_surface(profile, 80, 300, false);  // poles at both ends
  const Curve truth = truth_unit_height(profile);
  // Punch holes: drop every face touching a few scattered vertices.
  std::vector<std::uint8_t> keep(static_cast<std::size_t>(piece.num_faces()), 1);
  for (Eigen::Index f = 0; f < piece.num_faces(); ++f) {
    for (int k = 0; k < 3; ++k) {
      if (piece.triangles(f, k) % 997 == 5) keep[f] = 0;
    }
  }
  // Drop the base: every face entirely below 1 % of the height.
  for (Eigen::Index f = 0; f < piece.num_faces(); ++f) {
    bool low = true;
    for (int k = 0; k < 3; ++k) low = low && piece.positions(piece.triangles(f, k), 2) < 0.016;
    if (low) keep[f] = 0;
  }
  Mesh holed;
  holed.positions = piece.positions;
  std::vector<Eigen::Index> rows;
  for (Eigen::Index f = 0; f < piece.num_faces(); ++f) {
    if (keep[f]) rows.push_back(f);
  }
  holed.triangles.resize(static_cast<Eigen::Index>(rows.size()), 3);
  for (std::size_t i = 0; i < rows.size(); ++i) holed.triangles.row(static_cast<Eigen::Index>(i)) = piece.triangles.row(rows[i]);
  auto cleaned = repair_mesh(holed);
  REQUIRE(cleaned.ok());
  const Mesh scan = synth::transform_mesh(cleaned->mesh, synth::random_similarity(9));
  auto o = outline(scan);
  REQUIRE(o.ok());
  CHECK(o->axis.symmetry_score > 0.8);
  CHECK(hausdorff(o->curve, truth) < 0.02);
}

TEST_CASE("symmetric pieces score high, clearly non-symmetric shapes score low") {
  const Mesh symmetric[] = {synth::revolution_surface(collar_profile(), 64, 200), synth::cylinder(0.5, 2, 48, 10),
                            synth::capsule(0.4, 1.5, 48, 20),
                            synth::revolution_surface({{0, 0}, {0.8, 0}, {0.3, 0.5}, {0.5, 1.2}, {0, 1.5}}, 48, 100)};
  for (const auto& m : symmetric) {
    auto axis = symmetry_axis(synth::transform_mesh(m, synth::random_similarity(2)));
    REQUIRE(axis.ok());
    CHECK(axis->symmetry_score > 0.8);
  }
  Mesh bumped = synth::box({1.0, 0.8, 1.6}, 16);
  for (Eigen::Index v = 0; v < bumped.num_vertices(); ++v) {
    const Eigen::Vector3d p = bumped.positions.row(v);
    if (p.x() > 0.999) bumped.positions(v, 0) += 0.4 * std::exp(-((p.y() - 0.4) * (p.y() - 0.4) + (p.z() - 1.0) * (p.z() - 1.0)) / 0.05);
  }
  const Mesh asymmetric[] = {bumped, synth::bent_tube(0.2, 1.0, 2.0, 40, 24), synth::box({1.0, 0.5, 2.0}, 8)};
  for (const auto& m : asymmetric) {
    auto axis = symmetry_axis(m);
    REQUIRE(axis.ok());
    CHECK(axis->symmetry_score < 0.3);
  }
}

TEST_CASE("outline and axis reject what they cannot handle") {
  CHECK(symmetry_axis(Mesh{}).status().code() == ErrorCode::kDegenerateInput);
  const Mesh flat = synth::rectangle(1, 1, 4, 4);
  CHECK_FALSE(outline(flat).ok());
  // Posed, a flat piece has a rounding-error height along its normal: an axis there is an
  // error value, not an exception (it once overflowed the raster size and threw); an axis
  // found in the plane gives an ordinary outline.
  int refused = 0;
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    const Mesh posed = synth::transform_mesh(synth::rectangle(2, 1, 30, 15), synth::random_similarity(seed));
    Result<Outline> r = Status(ErrorCode::kInternal, "not run");
    CHECK_NOTHROW(r = outline(posed));
    if (!r.ok()) {
      ++refused;
      CHECK((r.status().code() == ErrorCode::kDegenerateInput || r.status().code() == ErrorCode::kLimitExceeded));
    }
  }
  CHECK(refused > 0);
  OutlineOptions bad;
  bad.samples = 1;
  CHECK(outline(synth::icosphere(2), bad).status().code() == ErrorCode::kInvalidArgument);
}
