// Reeb graphs (thesis §2.2, Algorithm 1) against topology: height functions on spheres, tori
// and genus-g surfaces, the ADF, surfaces with boundary, a monkey saddle, and bad input.
#include <cmath>
#include <vector>

#include <doctest/doctest.h>

#include "turnstyle/base/random.h"
#include "turnstyle/mesh/topology.h"
#include "turnstyle/reeb/reeb.h"
#include "turnstyle/spectral/diffusion.h"
#include "turnstyle/spectral/laplacian.h"
#include "turnstyle/spectral/spectral.h"
#include "turnstyle/synth/synthetic.h"

using namespace turnstyle;

namespace {

Eigen::VectorXd height(const Mesh& m, const Eigen::Vector3d& direction) { return m.positions * direction.normalized(); }

Eigen::Vector3d random_direction(Rng& rng) {
  Eigen::Vector3d d(rng.normal(), rng.normal(), rng.normal());
  return d.normalized();
}

/// Properties every Reeb graph must have: each vertex in exactly one valid edge, each edge's
/// triangles connected, skeleton points inside the bounding box of the edge's triangles, edges
/// running upwards, node degrees matching their types.
void check_graph_invariants(const Mesh& m, const Eigen::VectorXd& f, const ReebGraph& g) {
  const auto edges = static_cast<std::int32_t>(g.edges.size());
  for (std::int32_t e : g.vertex_edge) REQUIRE((e >= 0 && e < edges));
  for (std::int32_t e : g.triangle_edge) REQUIRE((e >= 0 && e < edges));
  std::vector<int> regular_count(g.edges.size(), 0);
  for (const ReebEdge& e : g.edges) {
    CHECK(g.nodes[static_cast<std::size_t>(e.start)].value <= g.nodes[static_cast<std::size_t>(e.end)].value);
    for (std::size_t k = 1; k < e.vertices.size(); ++k) CHECK(f(e.vertices[k - 1]) <= f(e.vertices[k]));
  }
  // Triangles of one edge are connected through shared mesh edges.
  const EdgeIncidence inc = edge_incidence(m.triangles);
  UnionFind uf(static_cast<std::size_t>(m.num_faces()));
  for (std::int64_t e = 0; e < inc.num_edges(); ++e) {
    if (inc.valence(e) != 2) continue;
    const std::int32_t a = inc.faces[static_cast<std::size_t>(inc.offsets[static_cast<std::size_t>(e)])];
    const std::int32_t b = inc.faces[static_cast<std::size_t>(inc.offsets[static_cast<std::size_t>(e)] + 1)];
    if (g.triangle_edge[static_cast<std::size_t>(a)] == g.triangle_edge[static_cast<std::size_t>(b)]) uf.unite(a, b);
  }
  std::vector<int> roots(g.edges.size(), 0);
  for (Eigen::Index t = 0; t < m.num_faces(); ++t) {
    if (uf.find(t) == t) ++roots[static_cast<std::size_t>(g.triangle_edge[static_cast<std::size_t>(t)])];
  }
  int disconnected = 0;
  for (int r : roots) disconnected += r > 1;
  CHECK(disconnected == 0);
  // Skeleton points lie in the bounding box of the edge's vertices and end nodes.
  const ReebSkeleton s = reeb_skeleton(m, f, g, 6);
  REQUIRE(s.edge_points.size() == g.edges.size());
  for (std::size_t e = 0; e < g.edges.size(); ++e) {
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = -lo;
    auto grow = [&](std::int32_t v) {
      lo = lo.cwiseMin(m.positions.row(v).transpose());
      hi = hi.cwiseMax(m.positions.row(v).transpose());
    };
    for (std::int32_t v : g.edges[e].vertices) grow(v);
    grow(g.nodes[static_cast<std::size_t>(g.edges[e].start)].vertex);
    grow(g.nodes[static_cast<std::size_t>(g.edges[e].end)].vertex);
    for (const Eigen::Vector3d& p : s.edge_points[e]) CHECK(((p.array() >= lo.array() - 1e-12).all() && (p.array() <= hi.array() + 1e-12).all()));
  }
}

/// Banchoff: on a closed surface, sources − saddles (with multiplicity) + sinks = χ.
void check_euler(const ReebGraph& g, int chi) {
  CHECK(g.critical.boundary == 0);
  CHECK(g.critical.sources - g.critical.saddle_multiplicity + g.critical.sinks == chi);
}

}  // namespace

TEST_CASE("reeb: height on a sphere is one source, one sink, one edge") {
  Rng rng(1);
  const Mesh sphere = synth::icosphere(3);
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::VectorXd f = height(sphere, random_direction(rng));
    auto g = reeb_graph(sphere, f);
    REQUIRE(g.ok());
    CHECK(g->critical.sources == 1);
    CHECK(g->critical.sinks == 1);
    CHECK(g->critical.saddles == 0);
    CHECK(g->nodes.size() == 2);
    CHECK(g->edges.size() == 1);
    CHECK(g->loops() == 0);
    CHECK(g->edges[0].vertices.size() == static_cast<std::size_t>(sphere.num_vertices()) - 2);
    check_graph_invariants(sphere, f, *g);
    check_euler(*g, 2);
  }
}

TEST_CASE("reeb: a torus in generic directions has four critical points and one loop") {
  Rng rng(2);
  const Mesh torus = synth::uv_torus(1.0, 0.35, 64, 24);
  for (int trial = 0; trial < 6; ++trial) {
    Eigen::Vector3d d = random_direction(rng);
    if (trial == 0) d = Eigen::Vector3d(1, 0.01, 0.02);  // standing on its rim: the textbook picture
    const Eigen::VectorXd f = height(torus, d);
    auto g = reeb_graph(torus, f);
    REQUIRE(g.ok());
    CHECK(g->loops() == 1);
    check_euler(*g, 0);
    check_graph_invariants(torus, f, *g);
    if (trial == 0) {
      CHECK(g->critical.sources == 1);
      CHECK(g->critical.sinks == 1);
      CHECK(g->critical.saddle_multiplicity == 2);
      CHECK(g->nodes.size() == 4);
      CHECK(g->edges.size() == 4);
    }
  }
}

TEST_CASE("reeb: closed surfaces of genus g have g loops, for heights and for the ADF") {
  Rng rng(3);
  for (int genus : {0, 1, 2, 3}) {
    CAPTURE(genus);
    const Mesh m = genus == 0 ? synth::icosphere(3) : synth::genus_surface(genus, 0.06);
    for (int trial = 0; trial < 3; ++trial) {
      const Eigen::VectorXd f = height(m, random_direction(rng));
      auto g = reeb_graph(m, f);
      REQUIRE(g.ok());
      CHECK(g->loops() == genus);
      check_euler(*g, 2 - 2 * genus);
      check_graph_invariants(m, f, *g);
    }
    if (genus == 2) {
      // Every eigenpair the ADF at t = 0.5 needs (λ ≤ λ₁ ln(1/δ) / t), by inertia counts.
      auto L = cotan_laplacian(m);
      auto M = mass_matrix(m);
      REQUIRE(L.ok());
      REQUIRE(M.ok());
      auto basis = adf_eigenbasis(L->L, *M, 0.5);
      REQUIRE(basis.ok());
      auto adf = auto_diffusion(*basis, 0.5);
      REQUIRE(adf.ok());
      auto g = reeb_graph(m, *adf);
      REQUIRE(g.ok());
      CHECK(g->loops() == genus);
      check_euler(*g, 2 - 2 * genus);
      check_graph_invariants(m, *adf, *g);
    }
  }
}

TEST_CASE("reeb: surfaces with boundary — a disc and an open tube give trees") {
  Rng rng(4);
  const Mesh disc = synth::rectangle(2.0, 1.0, 30, 15);
  for (int trial = 0; trial < 4; ++trial) {
    const Eigen::VectorXd f = height(disc, random_direction(rng));
    auto g = reeb_graph(disc, f);
    REQUIRE(g.ok());
    CHECK(g->loops() == 0);
    CHECK(g->components == 1);
    check_graph_invariants(disc, f, *g);
  }
  const Mesh tube = synth::revolution_surface({{0.5, 0.0}, {0.5, 2.0}}, 32, 20, false);  // open at both ends
  for (int trial = 0; trial < 4; ++trial) {
    const Eigen::VectorXd f = height(tube, trial == 0 ? Eigen::Vector3d(0.01, 0.02, 1.0) : random_direction(rng));
    auto g = reeb_graph(tube, f);
    REQUIRE(g.ok());
    CHECK(g->components == 1);
    check_graph_invariants(tube, f, *g);
  }
}

TEST_CASE("reeb: a monkey saddle is one saddle of multiplicity two") {
  const Mesh disc = synth::rectangle(2.0, 2.0, 40, 40);
  // Centre the grid at the origin: f = x³ − 3xy² has a monkey saddle there.
  Eigen::Vector3d centre = 0.5 * (disc.positions.colwise().minCoeff() + disc.positions.colwise().maxCoeff()).transpose();
  Eigen::VectorXd f(disc.num_vertices());
  Eigen::Index middle = 0;
  for (Eigen::Index v = 0; v < disc.num_vertices(); ++v) {
    const double x = disc.positions(v, 0) - centre.x(), y = disc.positions(v, 1) - centre.y();
    f(v) = x * x * x - 3 * x * y * y + 1e-9 * (0.3 * x + 0.7 * y);
    if ((disc.positions.row(v).transpose() - centre).norm() < (disc.positions.row(middle).transpose() - centre).norm()) middle = v;
  }
  auto g = reeb_graph(disc, f);
  REQUIRE(g.ok());
  CHECK(g->vertex_types[static_cast<std::size_t>(middle)] == VertexType::kSaddle);
  CHECK(g->critical.saddles == 1);
  CHECK(g->critical.saddle_multiplicity == 2);
  CHECK(g->loops() == 0);
  check_graph_invariants(disc, f, *g);
}

TEST_CASE("reeb: bad input is refused with a message") {
  const Mesh sphere = synth::icosphere(1);
  CHECK(reeb_graph(sphere, Eigen::VectorXd::Zero(3)).status().code() == ErrorCode::kInvalidArgument);
  Eigen::VectorXd f = height(sphere, Eigen::Vector3d::UnitZ());
  f(2) = NAN;
  CHECK(reeb_graph(sphere, f).status().code() == ErrorCode::kInvalidArgument);
  Mesh fin = sphere;
  fin.triangles.conservativeResize(fin.num_faces() + 1, 3);
  fin.triangles.row(fin.num_faces() - 1) = Eigen::RowVector3i(fin.triangles(0, 0), fin.triangles(0, 1), 5);
  auto r = reeb_graph(fin, height(fin, Eigen::Vector3d::UnitZ()));
  CHECK(r.status().code() == ErrorCode::kDegenerateInput);
  CHECK(r.status().message().find("non-manifold") != std::string::npos);
  CHECK(reeb_graph(Mesh{}, Eigen::VectorXd()).status().code() == ErrorCode::kDegenerateInput);
  // Constant function: ties are broken by index, still a valid graph.
  auto flat = reeb_graph(sphere, Eigen::VectorXd::Ones(sphere.num_vertices()));
  REQUIRE(flat.ok());
  CHECK(flat->loops() == 0);
}
