#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "support/meshes.h"
#include "turnstyle/base/random.h"
#include "turnstyle/mesh/topology.h"
#include "turnstyle/mesh/validate.h"
#include "turnstyle/synth/synthetic.h"

using namespace turnstyle;
using test::make;

TEST_CASE("a single triangle: one boundary loop, disc topology") {
  const auto r = validate_mesh(make({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {{0, 1, 2}}));
  CHECK(r.clean());
  CHECK(r.num_edges == 3);
  CHECK(r.boundary_loops == 1);
  REQUIRE(r.components.size() == 1);
  CHECK(r.components[0].euler_characteristic == 1);
  CHECK(r.components[0].genus == 0);
}

TEST_CASE("each problem class is counted exactly, with examples") {
  SUBCASE("inconsistent orientation") {
    const auto r = validate_mesh(make({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}}, {{0, 1, 2}, {0, 3, 2}}));
    CHECK(r.inconsistent_edges.count == 1);
    CHECK(r.components[0].orientable);
    CHECK_FALSE(r.clean());
  }
  SUBCASE("non-manifold edge: three faces on one edge") {
    const auto r = validate_mesh(make({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}},
                                      {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}}));
    CHECK(r.nonmanifold_edges.count == 1);
    CHECK_FALSE(r.components[0].manifold);
    CHECK(r.components[0].genus == -1);
  }
  SUBCASE("non-manifold vertex: a bow-tie") {
    const auto r = validate_mesh(make({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {-1, 0, 0}, {-1, -1, 0}}, {{0, 1, 2}, {0, 3, 4}}));
    CHECK(r.nonmanifold_vertices.count == 1);
    CHECK(r.nonmanifold_vertices.examples == std::vector<std::int64_t>{0});
    CHECK(r.nonmanifold_edges.count == 0);
    CHECK(r.boundary_loops == 2);  // the pinched boundary is two loops
  }
  SUBCASE("degenerate faces: repeated index and collinear corners") {
    const auto r = validate_mesh(make({{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {0, 1, 0}}, {{0, 1, 3}, {0, 0, 3}, {0, 1, 2}}));
    CHECK(r.degenerate_faces.count == 2);
    CHECK(r.degenerate_faces.examples == std::vector<std::int64_t>{1, 2});
  }
  SUBCASE("duplicate faces, whatever the corner order") {
    const auto r = validate_mesh(make({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {{0, 1, 2}, {1, 2, 0}, {2, 1, 0}}));
    CHECK(r.duplicate_faces.count == 2);
  }
  SUBCASE("indices out of range") {
    const auto r = validate_mesh(make({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {{0, 1, 2}, {0, 1, 3}, {-1, 1, 2}}));
    CHECK(r.out_of_range_faces.count == 2);
    CHECK(r.out_of_range_faces.examples == std::vector<std::int64_t>{1, 2});
  }
  SUBCASE("non-finite coordinates and isolated vertices") {
    Mesh m = make({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {5, 5, 5}, {6, 6, 6}}, {{0, 1, 2}});
    m.positions(4, 0) = NAN;
    const auto r = validate_mesh(m);
    CHECK(r.nonfinite_vertices.count == 1);
    CHECK(r.nonfinite_vertices.examples == std::vector<std::int64_t>{4});
    CHECK(r.isolated_vertices.count == 2);
    CHECK(r.problems().size() == 2);
  }
}

TEST_CASE("genus of closed synthetic surfaces") {
  struct Case {
    Mesh mesh;
    int genus;
  };
  const Case cases[] = {{synth::icosphere(3), 0}, {synth::uv_torus(1, 0.3, 40, 16), 1}, {synth::genus_surface(0, 0.08), 0},
                        {synth::genus_surface(2, 0.06), 2}, {synth::genus_surface(3, 0.06), 3}, {test::tetrahedron(), 0}};
  for (const auto& c : cases) {
    const auto r = validate_mesh(c.mesh);
    CHECK(r.clean());
    REQUIRE(r.components.size() == 1);
    CHECK(r.boundary_loops == 0);
    CHECK(r.components[0].genus == c.genus);
    CHECK(r.euler_characteristic == 2 - 2 * c.genus);
  }
}

TEST_CASE("boundaries, non-orientable strips and several components") {
  const auto rect = validate_mesh(synth::rectangle(2, 1, 8, 4));
  CHECK(rect.boundary_loops == 1);
  CHECK(rect.boundary_edges.count == 24);
  CHECK(rect.components[0].genus == 0);

  const auto tube = validate_mesh(synth::revolution_surface({{1, 0}, {1, 1}, {1, 2}}, 16, 0, false));
  CHECK(tube.boundary_loops == 2);
  CHECK(tube.components[0].genus == 0);

  const auto strip = validate_mesh(test::mobius());
  CHECK_FALSE(strip.components[0].orientable);
  CHECK(strip.components[0].genus == -1);
  CHECK(strip.boundary_loops == 1);
  CHECK(strip.inconsistent_edges.count >= 1);

  const auto two = validate_mesh(concatenate(synth::icosphere(1), synth::uv_torus(1, 0.3, 12, 8)));
  REQUIRE(two.components.size() == 2);
  CHECK(two.components[0].faces == 192);  // largest first: the torus
  CHECK(two.components[0].genus == 1);
  CHECK(two.components[1].genus == 0);
}

TEST_CASE("edge incidence: edges in (lo, hi) order, each edge's faces in face order, around a vertex of any valence") {
  // An icosphere's faces, shuffled, plus a fan of 40 faces around one new vertex (over 32
  // half-edges start there) and a face with a negative index, which is left out.
  Mesh m = synth::icosphere(2);
  const auto n = static_cast<std::int32_t>(m.num_vertices());
  std::vector<std::array<std::int32_t, 3>> faces;
  for (Eigen::Index f = 0; f < m.num_faces(); ++f) faces.push_back({m.triangles(f, 0), m.triangles(f, 1), m.triangles(f, 2)});
  for (std::int32_t i = 0; i < 40; ++i) faces.push_back({n, i, i + 1});
  Rng rng(4);
  for (std::size_t i = faces.size() - 1; i > 0; --i) std::swap(faces[i], faces[rng.below(i + 1)]);
  faces.push_back({-1, 0, 1});
  Triangles t(static_cast<Eigen::Index>(faces.size()), 3);
  for (std::size_t f = 0; f < faces.size(); ++f) t.row(static_cast<Eigen::Index>(f)) << faces[f][0], faces[f][1], faces[f][2];
  const EdgeIncidence inc = edge_incidence(t);
  // Brute force: every selected face's three edges, as (lo, hi, face, forward).
  std::vector<std::array<std::int32_t, 4>> expected;
  for (std::size_t f = 0; f + 1 < faces.size(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const std::int32_t a = faces[f][(k + 1) % 3], b = faces[f][(k + 2) % 3];
      expected.push_back({std::min(a, b), std::max(a, b), static_cast<std::int32_t>(f), a < b});
    }
  }
  std::sort(expected.begin(), expected.end());
  std::vector<std::array<std::int32_t, 4>> got;
  for (std::int64_t e = 0; e < inc.num_edges(); ++e) {
    if (e > 0) CHECK(inc.edges[static_cast<std::size_t>(e - 1)] < inc.edges[static_cast<std::size_t>(e)]);
    for (std::int64_t i = inc.offsets[static_cast<std::size_t>(e)]; i < inc.offsets[static_cast<std::size_t>(e + 1)]; ++i) {
      got.push_back({inc.edges[static_cast<std::size_t>(e)][0], inc.edges[static_cast<std::size_t>(e)][1], inc.faces[static_cast<std::size_t>(i)],
                     inc.forward[static_cast<std::size_t>(i)]});
    }
  }
  CHECK(got == expected);  // same half-edges, and already in (lo, hi, face) order
  for (std::size_t f = 0; f + 1 < faces.size(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const std::int32_t e = inc.face_edges[3 * f + static_cast<std::size_t>(k)];
      REQUIRE(e >= 0);
      const std::int32_t a = faces[f][(k + 1) % 3], b = faces[f][(k + 2) % 3];
      CHECK(inc.edges[static_cast<std::size_t>(e)] == std::array<std::int32_t, 2>{std::min(a, b), std::max(a, b)});
    }
  }
  for (int k = 0; k < 3; ++k) CHECK(inc.face_edges[3 * (faces.size() - 1) + static_cast<std::size_t>(k)] == -1);
  // An index far past the faces (the largest int32) takes the comparison sort: the same
  // order, and no table of 2³¹ vertices.
  Triangles far = t.topRows(t.rows() - 1);
  far.row(0) << std::numeric_limits<std::int32_t>::max(), far(0, 1), far(0, 2);
  const EdgeIncidence sparse = edge_incidence(far);
  CHECK(std::count_if(sparse.edges.begin(), sparse.edges.end(), [](const auto& e) { return e[1] == std::numeric_limits<std::int32_t>::max(); }) == 2);
  for (std::int64_t e = 1; e < sparse.num_edges(); ++e) CHECK(sparse.edges[static_cast<std::size_t>(e - 1)] < sparse.edges[static_cast<std::size_t>(e)]);
  CHECK(sparse.offsets.back() == 3 * far.rows());
}
