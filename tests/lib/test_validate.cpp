#include <doctest/doctest.h>

#include <cmath>

#include "support/meshes.h"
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
