// The conditions real pieces arrive in (issue 37): flat-shaded, hollow, lying, off the origin,
// in millimetres or metres, of 300 or of 60 000 triangles. The pipeline's outline stage must
// give the clean piece's outline for each (the Processor: prepare, axis, outline).
#include <doctest/doctest.h>

#include <cmath>

#include "turnstyle/pipeline/processor.h"
#include "turnstyle/shape/curves.h"
#include "turnstyle/synth/synthetic.h"
#include "support/curve_gap.h"

using namespace turnstyle;
using turnstyle::test::hausdorff;

namespace {

/// The outline stage alone.
FeatureOptions outline_only() {
  FeatureOptions o;
  o.descriptors = false;
  return o;
}

Curve outline_of(const Mesh& mesh) {
  auto f = Processor(outline_only()).features(mesh);
  REQUIRE(f.ok());
  REQUIRE(f->outline.has_value());
  return *f->outline;
}

synth::Similarity moved(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& translation, double scale) {
  synth::Similarity s;
  s.rotation = rotation;
  s.translation = translation;
  s.scale = scale;
  return s;
}

}  // namespace

TEST_CASE("each scan condition gives the clean piece's outline") {
  const auto style = synth::random_chess_style(7);
  for (auto piece : {synth::ChessPiece::kPawn, synth::ChessPiece::kRook, synth::ChessPiece::kQueen}) {
    CAPTURE(synth::chess_piece_name(piece));
    const auto profile = synth::chess_profile(piece, style);
    const Mesh clean = synth::revolution_surface(profile, 64, 200);
    const Curve truth = outline_of(clean);
    const Eigen::Matrix3d lying = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
    struct Condition {
      const char* name;
      Mesh mesh;
      double tolerance;  // unit height
    };
    const Condition conditions[] = {
        {"flat-shaded", synth::faceted(clean), 0.005},
        {"hollow, inner wall at 0.7 of the radius", synth::with_inner_wall(clean, 0.7), 0.005},
        {"lying along y", synth::transform_mesh(clean, moved(lying, Eigen::Vector3d::Zero(), 1.0)), 0.01},
        {"on a board square far from the origin", synth::transform_mesh(clean, moved(Eigen::Matrix3d::Identity(), {350, -20, 475}, 1.0)), 0.01},
        {"in millimetres", synth::transform_mesh(clean, moved(Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero(), 1000.0)), 0.005},
        {"in metres", synth::transform_mesh(clean, moved(Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero(), 0.001)), 0.005},
        {"60 000 triangles", synth::revolution_surface(profile, 120, 250), 0.01},
    };
    for (const Condition& c : conditions) {
      CAPTURE(c.name);
      CAPTURE(c.mesh.num_faces());
      CHECK(hausdorff(outline_of(c.mesh), truth) < c.tolerance);
    }
    // 300 triangles: flat-shaded, the outline of the same coarse piece; and that one within
    // what 16 profile points can draw of the fine one.
    const Mesh coarse = synth::revolution_surface(profile, 10, 16);
    CHECK(coarse.num_faces() < 300);
    const Curve coarse_outline = outline_of(coarse);
    CHECK(hausdorff(outline_of(synth::faceted(coarse)), coarse_outline) < 0.005);
    CHECK(hausdorff(coarse_outline, truth) < 0.08);
  }
}

TEST_CASE("the scan-condition generators: a faceted mesh has a component per face, a hollow one an inner wall") {
  const Mesh clean = synth::revolution_surface(synth::chess_profile(synth::ChessPiece::kPawn, synth::random_chess_style(3)), 24, 40);
  const Mesh facets = synth::faceted(clean);
  CHECK(facets.num_faces() == clean.num_faces());
  CHECK(facets.num_vertices() == 3 * clean.num_faces());
  for (Eigen::Index f = 0; f < clean.num_faces(); f += 17) {
    for (int k = 0; k < 3; ++k) CHECK(facets.positions.row(facets.triangles(f, k)) == clean.positions.row(clean.triangles(f, k)));
  }
  const Mesh hollow = synth::with_inner_wall(clean, 0.7);
  REQUIRE(hollow.num_vertices() == 2 * clean.num_vertices());
  CHECK(hollow.num_faces() == 2 * clean.num_faces());
  const Eigen::Index n = clean.num_vertices();
  for (Eigen::Index v = 0; v < n; v += 11) {
    CHECK(hollow.positions.row(n + v).head<2>().norm() == doctest::Approx(0.7 * clean.positions.row(v).head<2>().norm()));
    CHECK(hollow.positions(n + v, 2) == clean.positions(v, 2));
  }
  // The inner wall faces the other way: its signed volume is negative.
  double volume = 0;
  for (Eigen::Index f = clean.num_faces(); f < hollow.num_faces(); ++f) {
    const Eigen::Vector3d a = hollow.positions.row(hollow.triangles(f, 0)), b = hollow.positions.row(hollow.triangles(f, 1)),
                          c = hollow.positions.row(hollow.triangles(f, 2));
    volume += a.dot(b.cross(c)) / 6;
  }
  CHECK(volume < 0);
}
