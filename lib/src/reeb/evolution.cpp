#include "turnstyle/reeb/evolution.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>

#include "turnstyle/spectral/diffusion.h"

// Where chapter 6 is terse: ÂDF is taken on the shape scaled to unit area (ÂDF · A, mean 1),
// so edge lengths and σ do not depend on the shape's size; an edge's length is the ÂDF
// difference of its end nodes (§6.3.2);
// an intermediate graph sits at the geometric mean of the two times (the samples are
// logarithmic); where the recursion limit is reached with adjacency still disagreeing, the
// matches of the disagreeing edges are dropped rather than kept.

namespace turnstyle {
namespace {

struct Sample {
  double t = 0;
  Eigen::VectorXd f;
  ReebGraph graph;
};

Result<Sample> sample_at(const Mesh& mesh, const Eigenbasis& basis, double t) {
  Sample s;
  s.t = t;
  TS_ASSIGN_OR_RETURN(s.f, normalized_auto_diffusion(basis, t));
  s.f *= surface_area(mesh);  // ÂDF of the shape scaled to unit area: mean 1, scale-free
  TS_ASSIGN_OR_RETURN(s.graph, reeb_graph(mesh, s.f));
  return s;
}

double edge_length(const ReebGraph& g, std::size_t e) {
  return g.nodes[static_cast<std::size_t>(g.edges[e].end)].value - g.nodes[static_cast<std::size_t>(g.edges[e].start)].value;
}

/// Node classes of g once the edges not in `keep` are contracted.
std::vector<std::int32_t> contracted_nodes(const ReebGraph& g, const std::vector<bool>& keep) {
  std::vector<std::int32_t> parent(g.nodes.size());
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](std::int32_t x) {
    while (parent[static_cast<std::size_t>(x)] != x) x = parent[static_cast<std::size_t>(x)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(x)])];
    return x;
  };
  for (std::size_t e = 0; e < g.edges.size(); ++e) {
    if (keep[e]) continue;
    const std::int32_t a = find(g.edges[e].start), b = find(g.edges[e].end);
    parent[static_cast<std::size_t>(std::max(a, b))] = std::min(a, b);
  }
  std::vector<std::int32_t> out(g.nodes.size());
  for (std::size_t n = 0; n < out.size(); ++n) out[n] = find(static_cast<std::int32_t>(n));
  return out;
}

/// The matched pairs (a, b) whose adjacency disagrees with some other matched pair.
std::vector<std::int32_t> inconsistent_edges(const ReebGraph& a, const ReebGraph& b, const EdgeMatching& m) {
  std::vector<bool> keep_a(a.edges.size(), false), keep_b(b.edges.size(), false);
  std::vector<std::int32_t> matched;
  for (std::size_t e = 0; e < m.match.size(); ++e) {
    if (m.match[e] < 0) continue;
    keep_a[e] = true;
    keep_b[static_cast<std::size_t>(m.match[e])] = true;
    matched.push_back(static_cast<std::int32_t>(e));
  }
  const auto na = contracted_nodes(a, keep_a), nb = contracted_nodes(b, keep_b);
  auto ends = [](const ReebGraph& g, const std::vector<std::int32_t>& n, std::int32_t e) {
    return std::pair(n[static_cast<std::size_t>(g.edges[static_cast<std::size_t>(e)].start)],
                     n[static_cast<std::size_t>(g.edges[static_cast<std::size_t>(e)].end)]);
  };
  auto share = [](std::pair<std::int32_t, std::int32_t> x, std::pair<std::int32_t, std::int32_t> y) {
    return x.first == y.first || x.first == y.second || x.second == y.first || x.second == y.second;
  };
  std::vector<bool> bad(a.edges.size(), false);
  for (std::size_t i = 0; i < matched.size(); ++i) {
    for (std::size_t j = i + 1; j < matched.size(); ++j) {
      const std::int32_t e1 = matched[i], e2 = matched[j];
      if (share(ends(a, na, e1), ends(a, na, e2)) != share(ends(b, nb, m.match[static_cast<std::size_t>(e1)]), ends(b, nb, m.match[static_cast<std::size_t>(e2)]))) {
        bad[static_cast<std::size_t>(e1)] = bad[static_cast<std::size_t>(e2)] = true;
      }
    }
  }
  std::vector<std::int32_t> out;
  for (std::size_t e = 0; e < bad.size(); ++e) {
    if (bad[e]) out.push_back(static_cast<std::int32_t>(e));
  }
  return out;
}

/// a → b, through intermediate graphs where the direct matching's adjacency disagrees.
Result<EdgeMatching> match_samples(const Mesh& mesh, const Eigenbasis& basis, const Sample& a, const Sample& b,
                                   const EvolutionOptions& o, int depth, int& intermediates) {
  EdgeMatching direct = vote_edges(a.graph, b.graph, o.phi, o.min_edge_length);
  const std::vector<std::int32_t> bad = inconsistent_edges(a.graph, b.graph, direct);
  if (bad.empty()) return direct;
  if (depth >= o.max_intermediate_depth) {
    for (std::int32_t e : bad) direct.match[static_cast<std::size_t>(e)] = -1;
    return direct;
  }
  TS_ASSIGN_OR_RETURN(const Sample mid, sample_at(mesh, basis, std::sqrt(a.t * b.t)));
  ++intermediates;
  TS_ASSIGN_OR_RETURN(const EdgeMatching first, match_samples(mesh, basis, a, mid, o, depth + 1, intermediates));
  TS_ASSIGN_OR_RETURN(const EdgeMatching second, match_samples(mesh, basis, mid, b, o, depth + 1, intermediates));
  EdgeMatching composed;
  composed.match.assign(a.graph.edges.size(), -1);
  for (std::size_t e = 0; e < first.match.size(); ++e) {
    if (first.match[e] >= 0) composed.match[e] = second.match[static_cast<std::size_t>(first.match[e])];
  }
  return composed;
}

}  // namespace

EdgeMatching vote_edges(const ReebGraph& a, const ReebGraph& b, double phi, double min_edge_length) {
  EdgeMatching m;
  m.match.assign(a.edges.size(), -1);
  if (a.vertex_edge.size() != b.vertex_edge.size()) return m;
  std::vector<std::int64_t> size_a(a.edges.size(), 0), size_b(b.edges.size(), 0);
  std::map<std::pair<std::int32_t, std::int32_t>, std::int64_t> votes;
  for (std::size_t v = 0; v < a.vertex_edge.size(); ++v) {
    ++size_a[static_cast<std::size_t>(a.vertex_edge[v])];
    ++size_b[static_cast<std::size_t>(b.vertex_edge[v])];
    ++votes[{a.vertex_edge[v], b.vertex_edge[v]}];
  }
  for (const auto& [pair, count] : votes) {
    const auto ea = static_cast<std::size_t>(pair.first), eb = static_cast<std::size_t>(pair.second);
    if (edge_length(a, ea) < min_edge_length || edge_length(b, eb) < min_edge_length) continue;
    if (static_cast<double>(count) > phi * static_cast<double>(size_a[ea]) &&
        static_cast<double>(count) > phi * static_cast<double>(size_b[eb])) {
      m.match[ea] = pair.second;  // φ > 1/2: at most one such partner each way
    }
  }
  return m;
}

bool matching_consistent(const ReebGraph& a, const ReebGraph& b, const EdgeMatching& m) {
  return inconsistent_edges(a, b, m).empty();
}

Result<Evolution> track_reeb_evolution(const Mesh& mesh, const Eigenbasis& basis, const EvolutionOptions& o) {
  TS_RETURN_IF_ERROR(check_mesh(mesh));
  if (!(o.t_start > 0) || !(o.t_end >= o.t_start) || !(o.factor > 1) || !(o.phi > 0.5 && o.phi <= 1) ||
      std::log(o.t_end / o.t_start) / std::log(o.factor) > 10000) {
    return Status(ErrorCode::kInvalidArgument, "evolution: 0 < t_start ≤ t_end, factor > 1 (≤ 10 000 samples), 1/2 < φ ≤ 1");
  }
  if (basis.vertices() != mesh.num_vertices()) return Status(ErrorCode::kInvalidArgument, "evolution: the basis is for another mesh");
  Evolution out;
  for (double t = o.t_start; t <= o.t_end * (1 + 1e-9); t *= o.factor) out.times.push_back(t);
  std::vector<Sample> samples;
  for (double t : out.times) {
    auto s = sample_at(mesh, basis, t);
    if (!s.ok()) return s.status().with_context("evolution at t = " + std::to_string(t));
    out.graph_edges.push_back(static_cast<std::int32_t>(s->graph.edges.size()));
    samples.push_back(std::move(*s));
  }
  // Tracks: an edge continues the track of the edge matched to it in the previous sample.
  out.intermediate.assign(samples.size(), 0);
  std::vector<std::int32_t> track_of(samples[0].graph.edges.size(), -1);
  auto start_track = [&](int sample, std::int32_t edge) {
    EvolvingEdge e;
    e.first_sample = e.last_sample = sample;
    e.edges.push_back(edge);
    e.lengths.push_back(edge_length(samples[static_cast<std::size_t>(sample)].graph, static_cast<std::size_t>(edge)));
    out.tracks.push_back(std::move(e));
    return static_cast<std::int32_t>(out.tracks.size() - 1);
  };
  for (std::size_t e = 0; e < track_of.size(); ++e) track_of[e] = start_track(0, static_cast<std::int32_t>(e));
  for (std::size_t i = 1; i < samples.size(); ++i) {
    int intermediates = 0;
    TS_ASSIGN_OR_RETURN(const EdgeMatching m, match_samples(mesh, basis, samples[i - 1], samples[i], o, 0, intermediates));
    out.intermediate[i] = intermediates;
    std::vector<std::int32_t> next(samples[i].graph.edges.size(), -1);
    for (std::size_t e = 0; e < m.match.size(); ++e) {
      if (m.match[e] < 0) continue;
      EvolvingEdge& track = out.tracks[static_cast<std::size_t>(track_of[e])];
      track.last_sample = static_cast<int>(i);
      track.edges.push_back(m.match[e]);
      track.lengths.push_back(edge_length(samples[i].graph, static_cast<std::size_t>(m.match[e])));
      next[static_cast<std::size_t>(m.match[e])] = track_of[e];
    }
    for (std::size_t e = 0; e < next.size(); ++e) {
      if (next[e] < 0) next[e] = start_track(static_cast<int>(i), static_cast<std::int32_t>(e));
    }
    track_of = std::move(next);
  }
  for (EvolvingEdge& track : out.tracks) {
    const auto best = std::max_element(track.lengths.begin(), track.lengths.end());
    const auto k = static_cast<std::size_t>(best - track.lengths.begin());
    track.best_sample = track.first_sample + static_cast<int>(k);
    track.total_edge_length = *best;
    const ReebGraph& g = samples[static_cast<std::size_t>(track.best_sample)].graph;
    for (std::size_t v = 0; v < g.vertex_edge.size(); ++v) {
      if (g.vertex_edge[v] == track.edges[k]) track.best_region.push_back(static_cast<std::int32_t>(v));
    }
  }
  return out;
}

std::vector<std::int32_t> salient_regions(const Evolution& evolution, double theta, double sigma) {
  std::vector<std::int32_t> out;
  for (std::size_t i = 0; i < evolution.tracks.size(); ++i) {
    const EvolvingEdge& e = evolution.tracks[i];
    if (evolution.lifespan(e) > theta && e.total_edge_length > sigma) out.push_back(static_cast<std::int32_t>(i));
  }
  std::sort(out.begin(), out.end(), [&](std::int32_t a, std::int32_t b) {
    return evolution.tracks[static_cast<std::size_t>(a)].total_edge_length > evolution.tracks[static_cast<std::size_t>(b)].total_edge_length;
  });
  return out;
}

double salient_distance(const EvolvingEdge& a, const EvolvingEdge& b, double alpha) {
  const double dl = a.total_edge_length - b.total_edge_length, ds = a.best_sample - b.best_sample;
  return std::sqrt(dl * dl + alpha * ds * ds);
}

}  // namespace turnstyle
