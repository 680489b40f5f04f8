// Reeb graphs of the normalized ADF tracked across scales (chapter 6): voting matches a graph
// to itself, the tentacles' tips are salient regions, salient regions with their best scale
// and total edge length do not change under rigid motion and scaling, and retrieval by
// √(ΔTEL² + α ΔBS²) finds the same protrusion on a moved copy.
#include <doctest/doctest.h>

#include <set>

#include "support/adf_basis.h"
#include "turnstyle/reeb/evolution.h"
#include "turnstyle/spectral/diffusion.h"
#include "turnstyle/spectral/laplacian.h"
#include "turnstyle/synth/synthetic.h"

using namespace turnstyle;

namespace {

// A coarse mesh: at t = 0.05 the ADF already needs a fifth of its spectrum.
constexpr double kStart = 0.05;

Result<Evolution> evolution_of(const Mesh& m) {
  TS_ASSIGN_OR_RETURN(auto basis, testing::adf_basis_of(m, kStart));
  EvolutionOptions o;
  o.t_start = kStart;
  return track_reeb_evolution(m, basis, o);
}

/// The protrusion (index into t.tips) whose tip lies in the track's best region, or −1.
int protrusion_of(const EvolvingEdge& e, const synth::Tentacles& t) {
  for (std::size_t k = 0; k < t.tips.size(); ++k) {
    for (std::int32_t v : e.best_region) {
      if (v == t.tips[k]) return static_cast<int>(k);
    }
  }
  return -1;
}

}  // namespace

TEST_CASE("evolution: a Reeb graph matched with itself is the identity and consistent") {
  const Mesh m = synth::tentacles({0.8, 1.4}, 3, 2).mesh;
  auto basis = testing::adf_basis_of(m, 0.5);
  REQUIRE(basis.ok());
  auto f = normalized_auto_diffusion(*basis, 0.5);
  REQUIRE(f.ok());
  auto g = reeb_graph(m, *f * surface_area(m));
  REQUIRE(g.ok());
  const EdgeMatching same = vote_edges(*g, *g, 0.56, 0.0);
  for (std::size_t e = 0; e < same.match.size(); ++e) CHECK(same.match[e] == static_cast<std::int32_t>(e));
  CHECK(matching_consistent(*g, *g, same));
  // Short edges stay unmatched.
  const EdgeMatching strict = vote_edges(*g, *g, 0.56, 1e9);
  for (std::int32_t x : strict.match) CHECK(x == -1);
  // A swapped correspondence breaks adjacency when the two edges have different neighbours.
  EdgeMatching swapped = same;
  for (std::size_t a = 0; a < g->edges.size(); ++a) {
    for (std::size_t b = a + 1; b < g->edges.size(); ++b) {
      const auto& ea = g->edges[a];
      const auto& eb = g->edges[b];
      if (ea.start != eb.start && ea.start != eb.end && ea.end != eb.start && ea.end != eb.end) {
        std::swap(swapped.match[a], swapped.match[b]);
        CHECK_FALSE(matching_consistent(*g, *g, swapped));
        a = b = g->edges.size();
      }
    }
  }
}

TEST_CASE("evolution: every tentacle is a salient region, tracked over a long lifespan") {
  const auto t = synth::tentacles({0.8, 1.2, 1.6}, 3, 7);
  auto ev = evolution_of(t.mesh);
  REQUIRE(ev.ok());
  CHECK(ev->times.size() == 56);  // 0.05 ×1.1 … 10
  const std::vector<std::int32_t> salient = salient_regions(*ev, 0.5, 0.01);
  std::set<int> found;
  for (std::int32_t i : salient) {
    const EvolvingEdge& e = ev->tracks[static_cast<std::size_t>(i)];
    CHECK(ev->lifespan(e) > 0.5);
    CHECK(e.total_edge_length > 0.01);
    CHECK(e.best_sample >= e.first_sample);
    CHECK(e.best_sample <= e.last_sample);
    CHECK(e.edges.size() == static_cast<std::size_t>(e.last_sample - e.first_sample + 1));
    if (const int p = protrusion_of(e, t); p >= 0) found.insert(p);
  }
  CHECK(found.size() == 3);
  // The protrusions are the most salient: the three longest tracks hold the three tips.
  REQUIRE(salient.size() >= 3);
  std::set<int> top;
  for (int i = 0; i < 3; ++i) top.insert(protrusion_of(ev->tracks[static_cast<std::size_t>(salient[static_cast<std::size_t>(i)])], t));
  CHECK(top == std::set<int>{0, 1, 2});
  // Stricter thresholds keep fewer.
  CHECK(salient_regions(*ev, 1.5, 0.01).size() < salient.size());
}

TEST_CASE("evolution: tracks are unchanged by rigid motion and scaling, and retrieval finds the same protrusion") {
  const auto t = synth::tentacles({0.7, 1.1, 1.6}, 3, 4);
  auto a = evolution_of(t.mesh);
  REQUIRE(a.ok());
  const Mesh moved = synth::transform_mesh(t.mesh, synth::random_similarity(9, 10.0, 0.3, 3.0));
  auto b = evolution_of(moved);
  REQUIRE(b.ok());
  const auto sa = salient_regions(*a), sb = salient_regions(*b);
  // The salient regions are the same (the many plateau edges below min_edge_length, each
  // its own one-sample track, come and go with rounding and are not compared).
  REQUIRE(sa.size() == sb.size());
  REQUIRE(sa.size() >= 3);
  for (std::size_t k = 0; k < sa.size(); ++k) {
    const EvolvingEdge &x = a->tracks[static_cast<std::size_t>(sa[k])], &y = b->tracks[static_cast<std::size_t>(sb[k])];
    CHECK(x.total_edge_length == doctest::Approx(y.total_edge_length).epsilon(1e-6));
    CHECK(x.best_sample == y.best_sample);
    CHECK(a->lifespan(x) == doctest::Approx(b->lifespan(y)));
    CHECK(x.best_region == y.best_region);
  }
  int retrieved = 0;
  for (std::int32_t i : sa) {
    const EvolvingEdge& q = a->tracks[static_cast<std::size_t>(i)];
    const int p = protrusion_of(q, t);
    if (p < 0) continue;
    std::int32_t best = -1;
    double best_d = INFINITY;
    for (std::int32_t j : sb) {
      const double d = salient_distance(q, b->tracks[static_cast<std::size_t>(j)]);
      if (d < best_d) best_d = d, best = j;
    }
    REQUIRE(best >= 0);
    CHECK(best_d < 1e-6);
    retrieved += protrusion_of(b->tracks[static_cast<std::size_t>(best)], t) == p;
  }
  CHECK(retrieved >= 3);
  CHECK(salient_distance(a->tracks[0], a->tracks[0]) == 0.0);
}

TEST_CASE("evolution: bad options and a basis that does not reach the first time are errors") {
  const Mesh m = synth::icosphere(2);
  auto basis = testing::adf_basis_of(m, 1.0);
  REQUIRE(basis.ok());
  EvolutionOptions o;
  o.phi = 0.4;
  CHECK(track_reeb_evolution(m, *basis, o).status().code() == ErrorCode::kInvalidArgument);
  o = {};
  o.factor = 1.0;
  CHECK(track_reeb_evolution(m, *basis, o).status().code() == ErrorCode::kInvalidArgument);
  o = {};
  o.t_start = 0.05;  // needs far more eigenpairs than a basis for t = 1 holds
  CHECK_FALSE(track_reeb_evolution(m, *basis, o).ok());
  CHECK(track_reeb_evolution(synth::icosphere(3), *basis).status().code() == ErrorCode::kInvalidArgument);  // another mesh
  // Graphs of different meshes share no vertices to vote with: nothing is matched.
  auto f = normalized_auto_diffusion(*basis, 1.0);
  REQUIRE(f.ok());
  auto g = reeb_graph(m, *f);
  const Mesh other = synth::icosphere(1);
  auto h = reeb_graph(other, Eigen::VectorXd::LinSpaced(other.num_vertices(), 0, 1));
  REQUIRE(g.ok());
  REQUIRE(h.ok());
  for (std::int32_t x : vote_edges(*g, *h, 0.56, 0.0).match) CHECK(x == -1);
}
