#include <doctest/doctest.h>

#include "support/meshes.h"
#include "turnstyle/base/random.h"
#include "turnstyle/mesh/repair.h"
#include "turnstyle/mesh/validate.h"
#include "turnstyle/pipeline/processor.h"
#include "turnstyle/synth/synthetic.h"

using namespace turnstyle;

namespace {
double signed_volume(const Mesh& m) {
  double v = 0;
  for (Eigen::Index f = 0; f < m.num_faces(); ++f) {
    const Eigen::Vector3d a = m.positions.row(m.triangles(f, 0)), b = m.positions.row(m.triangles(f, 1)),
                          c = m.positions.row(m.triangles(f, 2));
    v += a.dot(b.cross(c)) / 6;
  }
  return v;
}

/// Every vertex split into one copy per incident face, as a scanner's triangle soup would.
Mesh soup(const Mesh& m) { return synth::faceted(m); }
}  // namespace

TEST_CASE("welding a triangle soup restores a closed genus-0 sphere") {
  const Mesh sphere = synth::icosphere(2);
  const Mesh s = soup(sphere);
  CHECK(validate_mesh(s).components.size() == static_cast<std::size_t>(sphere.num_faces()));
  auto r = repair_mesh(s);
  REQUIRE(r.ok());
  CHECK(r->report.vertices_welded == 3 * sphere.num_faces() - sphere.num_vertices());
  CHECK(r->mesh.num_vertices() == sphere.num_vertices());
  const auto report = validate_mesh(r->mesh);
  CHECK(report.clean());
  CHECK(report.components[0].genus == 0);
  // vertex_map sends every soup corner to the vertex at its position.
  for (Eigen::Index i = 0; i < s.num_vertices(); ++i) {
    REQUIRE(r->vertex_map[i] >= 0);
    CHECK((r->mesh.positions.row(r->vertex_map[i]) - s.positions.row(i)).norm() == 0.0);
  }
}

TEST_CASE("weld tolerance joins near-coincident vertices only when asked") {
  Mesh s = soup(synth::icosphere(1));
  s = synth::add_vertex_noise(s, 1e-7, 3);
  RepairOptions exact;
  auto r0 = repair_mesh(s, exact);
  REQUIRE(r0.ok());
  CHECK(r0->report.vertices_welded == 0);
  RepairOptions loose;
  loose.weld_tolerance = 1e-5;
  auto r1 = repair_mesh(s, loose);
  REQUIRE(r1.ok());
  CHECK(r1->mesh.num_vertices() == 42);
  CHECK(validate_mesh(r1->mesh).components[0].genus == 0);
}

TEST_CASE("welding clusters of near copies, across grid cells: each cluster becomes its first copy") {
  // 2000 clusters 1 apart, each of 1–4 copies within 2e-4 of its centre (the grid's cells are
  // the tolerance, 1e-3, so copies straddle cell borders), the copies in random order.
  const double tol = 1e-3;
  const int clusters = 2000;
  Rng rng(12);
  std::vector<int> cluster_of;
  for (int c = 0; c < clusters; ++c) {
    for (std::uint64_t k = 0, copies = 1 + rng.below(4); k < copies; ++k) cluster_of.push_back(c);
  }
  for (std::size_t i = cluster_of.size() - 1; i > 0; --i) std::swap(cluster_of[i], cluster_of[rng.below(i + 1)]);
  Mesh m;
  m.positions.resize(static_cast<Eigen::Index>(cluster_of.size()), 3);
  std::vector<std::vector<std::int32_t>> copies(clusters);
  for (std::size_t i = 0; i < cluster_of.size(); ++i) {
    const int c = cluster_of[i];
    const Eigen::Vector3d centre(c % 50 + 0.5e-3, (c / 50) % 40, 0.02 * (c % 7));
    m.positions.row(static_cast<Eigen::Index>(i)) = (centre + 2e-4 / std::sqrt(3.0) * Eigen::Vector3d(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1))).transpose();
    copies[static_cast<std::size_t>(c)].push_back(static_cast<std::int32_t>(i));
  }
  m.triangles.resize(clusters - 2, 3);
  for (int c = 0; c + 2 < clusters; ++c) m.triangles.row(c) << copies[c][0], copies[c + 1].back(), copies[c + 2][0];
  RepairOptions o;
  o.weld_tolerance = tol;
  o.orient_consistently = false;
  o.drop_unreferenced_vertices = false;
  auto r = repair_mesh(m, o);
  REQUIRE(r.ok());
  CHECK(r->report.vertices_welded == static_cast<std::int64_t>(cluster_of.size()) - clusters);
  int wrong = 0;
  for (const auto& members : copies) {
    for (std::int32_t i : members) wrong += r->vertex_map[static_cast<std::size_t>(i)] != members.front();
  }
  CHECK(wrong == 0);
}

TEST_CASE("orientation repair makes faces consistent and closed surfaces face outward") {
  Mesh m = synth::icosphere(3);
  Rng rng(5);
  int flipped = 0;
  for (Eigen::Index f = 0; f < m.num_faces(); ++f) {
    if (rng.uniform() < 0.3) {
      std::swap(m.triangles(f, 1), m.triangles(f, 2));
      ++flipped;
    }
  }
  CHECK(validate_mesh(m).inconsistent_edges.count > 0);
  auto r = repair_mesh(m);
  REQUIRE(r.ok());
  CHECK(r->report.faces_flipped == flipped);
  CHECK(validate_mesh(r->mesh).inconsistent_edges.count == 0);
  CHECK(signed_volume(r->mesh) > 0);

  // An inside-out sphere is turned outward.
  Mesh inverted = synth::icosphere(2);
  inverted.triangles.col(1).swap(inverted.triangles.col(2));
  auto r2 = repair_mesh(inverted);
  REQUIRE(r2.ok());
  CHECK(r2->report.faces_flipped == inverted.num_faces());
  CHECK(signed_volume(r2->mesh) > 0);
}

TEST_CASE("a non-orientable strip is reported and left alone") {
  auto r = repair_mesh(test::mobius());
  REQUIRE(r.ok());
  CHECK(r->report.non_orientable_components == 1);
  CHECK(r->report.faces_flipped == 0);
}

TEST_CASE("degenerate, duplicate and invalid faces are dropped and counted, unreferenced vertices too") {
  Mesh m = synth::icosphere(1);
  const auto f = m.num_faces();
  const auto n = m.num_vertices();
  m.positions.conservativeResize(n + 2, 3);
  m.positions.row(n) << 9, 9, 9;
  m.positions.row(n + 1) << NAN, 0, 0;
  m.triangles.conservativeResize(f + 4, 3);
  m.triangles.row(f) = m.triangles.row(0);
  m.triangles.row(f + 1) << 1, 1, 2;
  m.triangles.row(f + 2) << 0, 1, static_cast<int>(n + 1);
  m.triangles.row(f + 3) << 0, 1, 99;
  auto r = repair_mesh(m);
  REQUIRE(r.ok());
  CHECK(r->report.invalid_faces_dropped == 2);
  CHECK(r->report.duplicate_faces_dropped == 1);
  CHECK(r->report.degenerate_faces_dropped == 1);
  CHECK(r->report.unreferenced_vertices_dropped == 2);
  CHECK(r->vertex_map[n] == -1);
  CHECK(validate_mesh(r->mesh).clean());
  CHECK(r->report.actions().size() == 4);
}

TEST_CASE("keep_largest_component drops the rest") {
  const Mesh m = concatenate(synth::icosphere(1), synth::transform_mesh(synth::icosphere(3), {Eigen::Matrix3d::Identity(), Eigen::Vector3d(5, 0, 0), 1.0}));
  RepairOptions o;
  o.keep_largest_component = true;
  auto r = repair_mesh(m, o);
  REQUIRE(r.ok());
  CHECK(r->report.components_dropped == 1);
  CHECK(r->mesh.num_faces() == synth::icosphere(3).num_faces());
}

TEST_CASE("debris is dropped by area and by distance, the parts of a multi-part model stay") {
  // A body, a separate head a quarter of its size (a CAD pawn's ball) and a speck of debris.
  const Mesh body = synth::icosphere(3);
  const Mesh head = synth::transform_mesh(synth::icosphere(2), {Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 1.6), 0.5});
  const Mesh speck = synth::transform_mesh(synth::icosphere(1), {Eigen::Matrix3d::Identity(), Eigen::Vector3d(4, 0, 0), 0.01});
  const Mesh m = concatenate(concatenate(body, head), speck);
  RepairOptions o;
  o.min_component_area = 1e-3;
  auto r = repair_mesh(m, o);
  REQUIRE(r.ok());
  CHECK(r->report.components_dropped == 1);
  CHECK(r->report.faces_in_dropped_components == speck.num_faces());
  CHECK(r->mesh.num_faces() == body.num_faces() + head.num_faces());
  CHECK(surface_area(r->mesh) == doctest::Approx(surface_area(body) + surface_area(head)));
  // The face-count rule would have lost the head as well.
  o.keep_largest_component = true;
  auto largest = repair_mesh(m, o);
  REQUIRE(largest.ok());
  CHECK(largest->mesh.num_faces() == body.num_faces());
  // The prepare stage uses the area rule: the head stays, the speck goes.
  auto prepared = prepare_mesh(m);
  REQUIRE(prepared.ok());
  CHECK(prepared->num_faces() == body.num_faces() + head.num_faces());
  // A piece as large as the head but away from the body is detached debris.
  const Mesh away = synth::transform_mesh(synth::icosphere(2), {Eigen::Matrix3d::Identity(), Eigen::Vector3d(6, 0, 0), 0.5});
  o.keep_largest_component = false;
  o.drop_detached_components = true;
  auto detached = repair_mesh(concatenate(concatenate(body, head), away), o);
  REQUIRE(detached.ok());
  CHECK(detached->report.components_dropped == 1);
  CHECK(detached->mesh.num_faces() == body.num_faces() + head.num_faces());
}

TEST_CASE("repair of a mesh with no usable face is an error") {
  const Mesh m = test::make({{0, 0, 0}, {1, 0, 0}, {2, 0, 0}}, {{0, 1, 2}, {0, 0, 1}});
  const auto r = repair_mesh(m);
  REQUIRE_FALSE(r.ok());
  CHECK(r.status().code() == ErrorCode::kDegenerateInput);
}
