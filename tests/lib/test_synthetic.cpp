#include <doctest/doctest.h>

#include <cmath>

#include "turnstyle/mesh/repair.h"
#include "turnstyle/mesh/topology.h"
#include "turnstyle/mesh/validate.h"
#include "turnstyle/pipeline/processor.h"
#include "turnstyle/shape/curves.h"
#include "turnstyle/shape/outline.h"
#include "turnstyle/synth/synthetic.h"

using namespace turnstyle;

TEST_CASE("icosphere counts and radius") {
  for (int level = 0; level <= 4; ++level) {
    const Mesh s = synth::icosphere(level, 1.5);
    const auto p = 1 << (2 * level);
    CHECK(s.num_vertices() == 10 * p + 2);
    CHECK(s.num_faces() == 20 * p);
    CHECK(s.positions.rowwise().norm().minCoeff() == doctest::Approx(1.5));
  }
}

TEST_CASE("every generator gives a clean manifold with the expected topology") {
  struct Case {
    const char* name;
    Mesh mesh;
    int genus;
    int loops;
  };
  const Case cases[] = {
      {"torus", synth::uv_torus(2, 0.5, 32, 12), 1, 0},
      {"genus1", synth::genus_surface(1, 0.06), 1, 0},
      {"genus4", synth::genus_surface(4, 0.06), 4, 0},
      {"cylinder", synth::cylinder(1, 2, 24, 6), 0, 0},
      {"capsule", synth::capsule(0.5, 1, 24, 6), 0, 0},
      {"open tube", synth::revolution_surface({{1, 0}, {0.5, 1}, {1, 2}}, 20, 30, false), 0, 2},
      {"vase", synth::revolution_surface({{0, 0}, {1, 0}, {1.2, 1}, {0.6, 2}, {0, 2.2}}, 32, 40), 0, 0},
      {"rectangle", synth::rectangle(1, 1, 5, 5), 0, 1},
      {"tentacles", synth::tentacles({1, 2}, 3, 1).mesh, 0, 0},
      {"box", synth::box({1, 2, 3}, 4), 0, 0},
      {"bent tube", synth::bent_tube(0.2, 1.0, 2.0, 30, 16), 0, 0},
  };
  for (const auto& c : cases) {
    CAPTURE(c.name);
    const auto r = validate_mesh(c.mesh);
    CHECK(r.clean());
    REQUIRE(r.components.size() == 1);
    CHECK(r.components[0].genus == c.genus);
    CHECK(r.boundary_loops == c.loops);
    // Closed generators face outward: repair (which turns closed surfaces outward) flips nothing.
    CHECK(repair_mesh(c.mesh)->report.faces_flipped == 0);
  }
}

TEST_CASE("marching-tetrahedra surfaces lie on their isosurface and are well shaped") {
  const Mesh g = synth::genus_surface(2, 0.05);
  // The slab is 0.5 thick: every vertex is within that slab, and no triangle is a sliver.
  CHECK(g.positions.col(2).cwiseAbs().maxCoeff() == doctest::Approx(0.25).epsilon(0.02));
  const auto areas = face_areas(g);
  CHECK(areas.minCoeff() > 1e-4 * areas.mean());
}

TEST_CASE("generators are deterministic, noise and similarity depend on the seed") {
  const auto a = synth::tentacles({1, 1.5, 2}, 3, 7), b = synth::tentacles({1, 1.5, 2}, 3, 7);
  CHECK(a.mesh.positions == b.mesh.positions);
  const Mesh s = synth::icosphere(2);
  CHECK(synth::add_vertex_noise(s, 0.01, 1).positions == synth::add_vertex_noise(s, 0.01, 1).positions);
  CHECK(synth::add_vertex_noise(s, 0.01, 1).positions != synth::add_vertex_noise(s, 0.01, 2).positions);
  const auto t = synth::random_similarity(4);
  CHECK((t.rotation.transpose() * t.rotation - Eigen::Matrix3d::Identity()).norm() < 1e-12);
  CHECK(t.rotation.determinant() == doctest::Approx(1.0));
  CHECK(t.scale >= 0.5);
  CHECK(t.scale <= 2.0);
}

TEST_CASE("tentacle tips are the farthest vertices along their directions, ordered by length") {
  const auto t = synth::tentacles({0.5, 1.0, 1.5, 2.0}, 4, 3);
  REQUIRE(t.tips.size() == 4);
  for (std::size_t i = 0; i < 4; ++i) {
    const double r = t.mesh.positions.row(t.tips[i]).norm();
    CHECK(r == doctest::Approx(1.0 + 0.5 * (i + 1)).epsilon(0.03));
  }
}

TEST_CASE("chess sets differ in each function's proportions, not by one scale, and their pieces stay in height order") {
  // The height of a piece relative to the set's pawn: the highest point of its profile.
  auto top = [](const synth::ChessStyle& st, synth::ChessPiece piece) {
    double h = 0;
    for (const synth::ProfilePoint& p : synth::chess_profile(piece, st)) h = std::max(h, p.height);
    return h;
  };
  auto relative_height = [&](const synth::ChessStyle& st, synth::ChessPiece piece) { return top(st, piece) / top(st, synth::ChessPiece::kPawn); };
  double lowest_king = 1e9, highest_king = 0;
  for (std::uint64_t seed = 1; seed <= 40; ++seed) {
    const synth::ChessStyle st = synth::random_chess_style(seed);
    for (int f = 1; f < synth::kChessPieces; ++f) {
      CHECK(relative_height(st, static_cast<synth::ChessPiece>(f)) > relative_height(st, static_cast<synth::ChessPiece>(f - 1)));
    }
    const double king = relative_height(st, synth::ChessPiece::kKing);
    lowest_king = std::min(lowest_king, king);
    highest_king = std::max(highest_king, king);
  }
  // Real sets: 1.62 (BrutalChess) to 1.99 (DreamChess) pawns tall. One table times one scale
  // would give every set the same ratio.
  CHECK(lowest_king < 1.75);
  CHECK(highest_king > 1.95);
}

TEST_CASE("the mirror side's crowns are alike but not mirror copies, unless side_variation is 0") {
  synth::MouthStyle style = synth::random_mouth_style(7);
  for (int t = 0; t < synth::kToothTypes; ++t) {
    const auto type = static_cast<synth::ToothType>(t);
    CAPTURE(t);
    Mesh first = synth::tooth_crown(type, style, false);
    first.positions.col(0) *= -1.0;  // mirrored by hand: what the other side was before
    const Mesh other = synth::tooth_crown(type, style, true);
    REQUIRE(other.num_vertices() == first.num_vertices());
    const double size = (first.positions.colwise().maxCoeff() - first.positions.colwise().minCoeff()).norm();
    const double apart = (other.positions - first.positions).rowwise().norm().maxCoeff();
    CHECK(apart > 1e-3 * size);
    CHECK(apart < 0.1 * size);
    synth::MouthStyle exact = style;
    exact.side_variation = 0.0;
    exact.roughness = 0.0;  // the ripple of each side is its own
    Mesh exact_first = synth::tooth_crown(type, exact, false);
    exact_first.positions.col(0) *= -1.0;
    CHECK((synth::tooth_crown(type, exact, true).positions - exact_first.positions).cwiseAbs().maxCoeff() < 1e-12);
  }
}

TEST_CASE("a separate-head pawn is two closed parts that the prepare stage keeps, with the one-part pawn's outline") {
  synth::ChessStyle style = synth::random_chess_style(4);
  style.separate_head = true;
  const Mesh two = synth::scanned_chess_piece(synth::ChessPiece::kPawn, style, 17, 0);
  style.separate_head = false;
  const Mesh one = synth::scanned_chess_piece(synth::ChessPiece::kPawn, style, 17, 0);
  CHECK(vertex_components(two.num_vertices(), two.triangles).count == 2);
  CHECK(vertex_components(one.num_vertices(), one.triangles).count == 1);
  auto prepared = prepare_mesh(two);
  REQUIRE(prepared.ok());
  CHECK(prepared->num_faces() == two.num_faces());
  CHECK(vertex_components(prepared->num_vertices(), prepared->triangles).count == 2);
  // The silhouette of the union is the one-part pawn's: closer to it than a rescan of the
  // one-part pawn (another tessellation and noise) is, while the body without its ball — what
  // keeping the largest component made of it — is not.
  auto curve_of = [](const Mesh& m) {
    auto p = prepare_mesh(m);
    REQUIRE(p.ok());
    auto o = outline(*p);
    REQUIRE(o.ok());
    return o->curve;
  };
  auto distance = [](const Curve& a, const Curve& b) {
    auto d = ctiw_distance(a, b);
    REQUIRE(d.ok());
    return d->distance;
  };
  const Curve one_curve = curve_of(one);
  const double rescan = distance(one_curve, curve_of(synth::scanned_chess_piece(synth::ChessPiece::kPawn, style, 18, 0)));
  CHECK(distance(curve_of(two), one_curve) < rescan);
  RepairOptions largest;
  largest.keep_largest_component = true;
  auto headless = repair_mesh(two, largest);
  REQUIRE(headless.ok());
  CHECK(distance(curve_of(headless->mesh), one_curve) > 1.5 * rescan);
}
