#include "turnstyle/reeb/reeb.h"

#include <algorithm>
#include <map>
#include <cmath>
#include <numeric>
#include <set>
#include <string>

#include "turnstyle/mesh/topology.h"

namespace turnstyle {

const char* vertex_type_name(VertexType type) {
  switch (type) {
    case VertexType::kRegular: return "regular";
    case VertexType::kSource: return "source";
    case VertexType::kSink: return "sink";
    case VertexType::kSaddle: return "saddle";
    case VertexType::kBoundary: return "boundary";
  }
  return "?";
}

namespace {

/// The sweep's state: ranks, adjacency and the active-triangle labels.
class Sweep {
 public:
  Sweep(const Mesh& mesh, const Eigen::VectorXd& f)
      : mesh_(mesh), f_(f), nv_(mesh.num_vertices()), nf_(mesh.num_faces()), tokens_(static_cast<std::size_t>(2 * nf_ + 4)) {
    order_.resize(static_cast<std::size_t>(nv_));
    std::iota(order_.begin(), order_.end(), 0);
    std::sort(order_.begin(), order_.end(), [&](std::int32_t a, std::int32_t b) { return f(a) < f(b) || (f(a) == f(b) && a < b); });
    rank_.resize(static_cast<std::size_t>(nv_));
    for (std::size_t r = 0; r < order_.size(); ++r) rank_[static_cast<std::size_t>(order_[r])] = static_cast<std::int64_t>(r);
    // Incident faces per vertex (CSR) and each face's neighbour across the edge opposite corner k.
    offsets_.assign(static_cast<std::size_t>(nv_) + 1, 0);
    for (Eigen::Index t = 0; t < nf_; ++t) {
      for (int k = 0; k < 3; ++k) ++offsets_[static_cast<std::size_t>(mesh.triangles(t, k)) + 1];
    }
    for (std::size_t v = 0; v < static_cast<std::size_t>(nv_); ++v) offsets_[v + 1] += offsets_[v];
    incident_.resize(static_cast<std::size_t>(offsets_.back()));
    std::vector<std::int64_t> fill(offsets_.begin(), offsets_.end() - 1);
    for (Eigen::Index t = 0; t < nf_; ++t) {
      for (int k = 0; k < 3; ++k) incident_[static_cast<std::size_t>(fill[static_cast<std::size_t>(mesh.triangles(t, k))]++)] = static_cast<std::int32_t>(t);
    }
    neighbor_.assign(static_cast<std::size_t>(3 * nf_), -1);
    for (Eigen::Index t = 0; t < nf_ && status_.ok(); ++t) {
      for (int k = 0; k < 3; ++k) {
        const std::int32_t a = mesh.triangles(t, (k + 1) % 3), b = mesh.triangles(t, (k + 2) % 3);
        int others = 0;
        for (std::int64_t j = offsets_[static_cast<std::size_t>(a)]; j < offsets_[static_cast<std::size_t>(a) + 1]; ++j) {
          const std::int32_t u = incident_[static_cast<std::size_t>(j)];
          if (u == t || (mesh.triangles(u, 0) != b && mesh.triangles(u, 1) != b && mesh.triangles(u, 2) != b)) continue;
          neighbor_[static_cast<std::size_t>(3 * t + k)] = u;
          ++others;
        }
        if (others > 1) {
          status_ = Status(ErrorCode::kDegenerateInput, "Reeb graph: non-manifold edge (" + std::to_string(std::min(a, b)) + ", " +
                                                            std::to_string(std::max(a, b)) + ") has " + std::to_string(others + 1) + " faces");
          break;
        }
      }
    }
    token_.assign(static_cast<std::size_t>(nf_), -1);
    stamp_.assign(static_cast<std::size_t>(nf_), 0);
  }

  std::int64_t rank(std::int32_t v) const { return rank_[static_cast<std::size_t>(v)]; }
  std::int64_t corner_rank(Eigen::Index t, int k) const { return rank(mesh_.triangles(t, k)); }
  std::int64_t min_rank(Eigen::Index t) const { return std::min({corner_rank(t, 0), corner_rank(t, 1), corner_rank(t, 2)}); }
  std::int64_t max_rank(Eigen::Index t) const { return std::max({corner_rank(t, 0), corner_rank(t, 1), corner_rank(t, 2)}); }

  /// Does the edge opposite corner k of t cross the level just above rank i?
  bool crosses(Eigen::Index t, int k, std::int64_t i) const {
    return (corner_rank(t, (k + 1) % 3) <= i) != (corner_rank(t, (k + 2) % 3) <= i);
  }

  /// TraceLevelSetTriangles: the triangles of the level-set component just above rank i that
  /// passes through t0, walking from triangle to triangle across crossing edges (both ways
  /// when the level set is open at a boundary).
  std::vector<std::int32_t> trace(std::int32_t t0, std::int64_t i) {
    ++current_stamp_;
    std::vector<std::int32_t> out = {t0};
    stamp_[static_cast<std::size_t>(t0)] = current_stamp_;
    int exits[2], n = 0;
    for (int k = 0; k < 3; ++k) {
      if (crosses(t0, k, i) && n < 2) exits[n++] = k;
    }
    for (int side = 0; side < n; ++side) {
      std::int32_t t = t0;
      int k = exits[side];
      while (true) {
        const std::int32_t next = neighbor_[static_cast<std::size_t>(3 * t + k)];
        if (next < 0 || stamp_[static_cast<std::size_t>(next)] == current_stamp_) break;  // boundary, or closed
        // The edge we came across is the one opposite next's corner that t does not have.
        const std::int32_t a = mesh_.triangles(t, (k + 1) % 3), b = mesh_.triangles(t, (k + 2) % 3);
        stamp_[static_cast<std::size_t>(next)] = current_stamp_;
        out.push_back(next);
        int exit = -1;
        for (int j = 0; j < 3; ++j) {
          const std::int32_t c = mesh_.triangles(next, j);
          if (c != a && c != b) continue;  // the entry edge is opposite the corner that is neither
          if (crosses(next, j, i)) exit = j;
        }
        if (exit < 0) break;
        t = next;
        k = exit;
      }
      if (side == 0 && n == 2 && neighbor_[static_cast<std::size_t>(3 * t + k)] >= 0) break;  // came round: closed curve
    }
    return out;
  }

  VertexType classify(std::int32_t v, bool& boundary, std::int64_t& lower_runs) {
    // Runs of lower / upper neighbours in the link: components of the link graph (edges a–b
    // of the triangles (v, a, b)) restricted to lower or upper vertices.
    std::vector<std::int32_t>& link = link_;
    std::vector<std::pair<std::int32_t, std::int32_t>>& link_edges = link_edges_;
    link.clear();
    link_edges.clear();
    boundary = false;
    for (std::int64_t j = offsets_[static_cast<std::size_t>(v)]; j < offsets_[static_cast<std::size_t>(v) + 1]; ++j) {
      const std::int32_t t = incident_[static_cast<std::size_t>(j)];
      int c = 0;
      while (mesh_.triangles(t, c) != v) ++c;
      const std::int32_t a = mesh_.triangles(t, (c + 1) % 3), b = mesh_.triangles(t, (c + 2) % 3);
      link.push_back(a);
      link.push_back(b);
      link_edges.emplace_back(a, b);
      if (neighbor_[static_cast<std::size_t>(3 * t + (c + 1) % 3)] < 0 || neighbor_[static_cast<std::size_t>(3 * t + (c + 2) % 3)] < 0) boundary = true;
    }
    std::sort(link.begin(), link.end());
    link.erase(std::unique(link.begin(), link.end()), link.end());
    auto local = [&](std::int32_t u) { return std::lower_bound(link.begin(), link.end(), u) - link.begin(); };
    SmallSets uf(link_parent_, link.size());
    const std::int64_t r = rank(v);
    for (const auto& [a, b] : link_edges) {
      if ((rank(a) < r) == (rank(b) < r)) uf.unite(local(a), local(b));
    }
    std::int64_t lower = 0, upper = 0;
    for (std::size_t j = 0; j < link.size(); ++j) {
      if (uf.find(j) != j) continue;
      (rank(link[j]) < r ? lower : upper)++;
    }
    lower_runs = lower;
    if (boundary) return VertexType::kBoundary;
    if (lower == 0) return VertexType::kSource;
    if (upper == 0) return VertexType::kSink;
    if (lower == 1 && upper == 1) return VertexType::kRegular;
    return VertexType::kSaddle;
  }

  /// The sweep of Algorithm 1 (§2.2): vertices in increasing f; a regular vertex extends the edge below it,
  /// every other vertex is a node that closes the edges below and opens one edge per
  /// level-set component above.
  Result<ReebGraph> run() {
    ReebGraph g;
    g.vertex_edge.assign(static_cast<std::size_t>(nv_), -1);
    g.triangle_edge.assign(static_cast<std::size_t>(nf_), -1);
    g.vertex_types.assign(static_cast<std::size_t>(nv_), VertexType::kRegular);
    token_edge_.assign(tokens_.size(), -1);
    next_token_ = 0;
    std::vector<std::int32_t> lower, middle, upper, below_edges;
    for (std::int32_t v : order_) {
      const std::int64_t i = rank(v);
      bool boundary = false;
      std::int64_t lower_runs = 0;
      const VertexType type = classify(v, boundary, lower_runs);
      g.vertex_types[static_cast<std::size_t>(v)] = type;
      count_critical(g.critical, type, lower_runs);
      // The star of v: triangles ending at v (lower), through it (middle), starting at it (upper).
      lower.clear(), middle.clear(), upper.clear(), below_edges.clear();
      for (std::int64_t j = offsets_[static_cast<std::size_t>(v)]; j < offsets_[static_cast<std::size_t>(v) + 1]; ++j) {
        const std::int32_t t = incident_[static_cast<std::size_t>(j)];
        (max_rank(t) == i ? lower : min_rank(t) == i ? upper : middle).push_back(t);
      }
      std::int64_t continuing_token = -1;
      below_tokens_.clear();
      for (const auto* set : {&lower, &middle}) {
        for (std::int32_t t : *set) {
          if (token_[static_cast<std::size_t>(t)] < 0) return Status(ErrorCode::kInternal, "Reeb sweep: an active triangle without an edge");
          below_edges.push_back(edge_of(t));
          continuing_token = token_[static_cast<std::size_t>(t)];
          below_tokens_.push_back(continuing_token);
        }
      }
      std::sort(below_edges.begin(), below_edges.end());
      below_edges.erase(std::unique(below_edges.begin(), below_edges.end()), below_edges.end());
      for (std::int32_t t : lower) {
        g.triangle_edge[static_cast<std::size_t>(t)] = edge_of(t);
        token_[static_cast<std::size_t>(t)] = -1;
      }
      const std::vector<std::vector<std::int32_t>> components = level_components_above(v, i, middle, upper);
      if (below_edges.size() == 1 && components.size() == 1) {
        // Regular: one level-set component continues one edge.
        const std::int32_t e = below_edges[0];
        g.edges[static_cast<std::size_t>(e)].vertices.push_back(v);
        g.vertex_edge[static_cast<std::size_t>(v)] = e;
        for (std::int32_t t : upper) token_[static_cast<std::size_t>(t)] = continuing_token;
        continue;
      }
      // A node: close the edges below, open one edge per component above.
      g.nodes.push_back({v, type, f_(v)});
      const auto node = static_cast<std::int32_t>(g.nodes.size() - 1);
      for (std::int32_t e : below_edges) g.edges[static_cast<std::size_t>(e)].end = node;
      if (components.empty()) {
        g.vertex_edge[static_cast<std::size_t>(v)] = below_edges.empty() ? -1 : below_edges[0];
        if (below_edges.empty()) return Status(ErrorCode::kInternal, "Reeb sweep: an isolated vertex");
        continue;
      }
      open_edges(g, v, node, components, upper);
      if (next_token_ + 4 >= static_cast<std::int64_t>(tokens_.size())) return Status(ErrorCode::kInternal, "Reeb sweep: out of edge labels");
    }
    for (const ReebEdge& e : g.edges) {
      if (e.end < 0) return Status(ErrorCode::kInternal, "Reeb sweep: an edge was never closed");
    }
    UnionFind comps(g.nodes.size());
    for (const ReebEdge& e : g.edges) comps.unite(e.start, e.end);
    for (std::size_t n = 0; n < g.nodes.size(); ++n) g.components += comps.find(static_cast<std::int64_t>(n)) == static_cast<std::int64_t>(n);
    return g;
  }

 private:
  /// The Reeb edge an active triangle's label belongs to.
  std::int32_t edge_of(std::int32_t t) { return token_edge_[static_cast<std::size_t>(tokens_.find(token_[static_cast<std::size_t>(t)]))]; }

  static void count_critical(CriticalCounts& c, VertexType type, std::int64_t lower_runs) {
    switch (type) {
      case VertexType::kSource: ++c.sources; break;
      case VertexType::kSink: ++c.sinks; break;
      case VertexType::kSaddle: ++c.saddles, c.saddle_multiplicity += lower_runs - 1; break;
      case VertexType::kBoundary: ++c.boundary; break;
      case VertexType::kRegular: break;
    }
  }

  /// The level-set components just above v (rank i), from the triangles above it (middle
  /// and upper): its upper arcs are those triangles joined across edges (v, u) with u above
  /// v. One arc gives one component, returned empty (its far triangles keep their labels);
  /// several are told apart by tracing (TraceLevelSetTriangles).
  std::vector<std::vector<std::int32_t>> level_components_above(std::int32_t v, std::int64_t i, const std::vector<std::int32_t>& middle,
                                                                const std::vector<std::int32_t>& upper) {
    std::vector<std::int32_t>& above = above_;
    above.assign(middle.begin(), middle.end());
    above.insert(above.end(), upper.begin(), upper.end());
    std::sort(above.begin(), above.end());
    SmallSets arcs(arc_parent_, above.size());
    for (std::size_t a = 0; a < above.size(); ++a) {
      const std::int32_t t = above[a];
      for (int k = 0; k < 3; ++k) {
        const std::int32_t x = mesh_.triangles(t, (k + 1) % 3), y = mesh_.triangles(t, (k + 2) % 3);
        const std::int32_t u = x == v ? y : y == v ? x : -1;
        if (u < 0 || rank(u) < i) continue;
        const std::int32_t nb = neighbor_[static_cast<std::size_t>(3 * t + k)];
        const auto it = std::lower_bound(above.begin(), above.end(), nb);
        if (nb >= 0 && it != above.end() && *it == nb) arcs.unite(a, static_cast<std::size_t>(it - above.begin()));
      }
    }
    std::vector<std::size_t>& arc_roots = arc_roots_;
    arc_roots.clear();
    for (std::size_t a = 0; a < above.size(); ++a) {
      if (arcs.find(a) == a) arc_roots.push_back(a);
    }
    std::vector<std::vector<std::int32_t>> components;
    if (arc_roots.size() == 1) {
      components.push_back({});
    } else if (arc_roots.size() > 1) {
      std::vector<bool> arc_done(above.size(), false);
      for (std::size_t root : arc_roots) {
        if (arc_done[root]) continue;
        std::vector<std::int32_t> comp = trace(above[root], i);
        for (std::int32_t t : comp) {
          const auto it = std::lower_bound(above.begin(), above.end(), t);
          if (it != above.end() && *it == t) arc_done[arcs.find(static_cast<std::size_t>(it - above.begin()))] = true;
        }
        components.push_back(std::move(comp));
      }
    }
    return components;
  }

  /// At node `node` (vertex v): one new edge per level-set component above, with a fresh label.
  /// One component (a merge or a source): the edges below all continue as it. Several (a
  /// split): each traced component takes its label, and an old label it replaces continues as
  /// its edge for any part of that level set the traces did not reach (possible only where a
  /// level set is open at a boundary).
  void open_edges(ReebGraph& g, std::int32_t v, std::int32_t node, const std::vector<std::vector<std::int32_t>>& components,
                  const std::vector<std::int32_t>& upper) {
    // Old labels of each traced component, read before any relabelling.
    std::vector<std::vector<std::int64_t>> replaced(components.size());
    if (components.size() > 1) {
      std::set<std::int64_t> claimed;
      for (std::size_t c = 0; c < components.size(); ++c) {
        for (std::int32_t t : components[c]) {
          const std::int64_t tok = token_[static_cast<std::size_t>(t)];
          if (tok >= 0 && claimed.insert(tokens_.find(tok)).second) replaced[c].push_back(tokens_.find(tok));
        }
      }
    }
    for (std::size_t c = 0; c < components.size(); ++c) {
      g.edges.push_back({node, -1, {}});
      const auto e = static_cast<std::int32_t>(g.edges.size() - 1);
      if (c == 0) g.vertex_edge[static_cast<std::size_t>(v)] = e;
      const std::int64_t token = next_token_++;
      token_edge_[static_cast<std::size_t>(token)] = e;
      if (components.size() == 1) {
        for (std::int64_t b : below_tokens_) tokens_.unite(b, token);
        for (std::int32_t t : upper) token_[static_cast<std::size_t>(t)] = token;
      } else {
        for (std::int32_t t : components[c]) token_[static_cast<std::size_t>(t)] = token;
        for (std::int64_t r : replaced[c]) tokens_.unite(r, token);
      }
      token_edge_[static_cast<std::size_t>(tokens_.find(token))] = e;
    }
  }

 private:
  /// Union–find over a few local indices, on a reused buffer.
  class SmallSets {
   public:
    SmallSets(std::vector<std::size_t>& parent, std::size_t n) : p_(parent) {
      p_.resize(n);
      std::iota(p_.begin(), p_.end(), std::size_t{0});
    }
    std::size_t find(std::size_t x) {
      while (p_[x] != x) x = p_[x] = p_[p_[x]];
      return x;
    }
    void unite(std::size_t a, std::size_t b) {
      a = find(a), b = find(b);
      if (a != b) p_[std::max(a, b)] = std::min(a, b);
    }

   private:
    std::vector<std::size_t>& p_;
  };

 public:
  const std::vector<std::int32_t>& neighbors() const { return neighbor_; }
  const Status& status() const { return status_; }

 private:
  const Mesh& mesh_;
  const Eigen::VectorXd& f_;
  Status status_;
  std::vector<std::int32_t> link_, above_;
  std::vector<std::pair<std::int32_t, std::int32_t>> link_edges_;
  std::vector<std::size_t> link_parent_, arc_parent_, arc_roots_;
  std::vector<std::int64_t> below_tokens_;      // the labels of the triangles below the vertex swept
  std::vector<std::int32_t> token_edge_;        // label (a union–find root) → its Reeb edge
  std::int64_t next_token_ = 0;
  Eigen::Index nv_, nf_;
  std::vector<std::int32_t> order_;
  std::vector<std::int64_t> rank_, offsets_;
  std::vector<std::int32_t> incident_, neighbor_;
  std::vector<std::int64_t> token_;
  std::vector<std::uint32_t> stamp_;
  std::uint32_t current_stamp_ = 0;
  UnionFind tokens_;
};

/// Whole triangles approximate an edge's area (the preimage of the edge, bounded by level
/// sets through triangles): a triangle goes to the edge of the top of its level set. Near
/// nodes that can leave a few triangles of an edge cut off from the rest of its area; each
/// such stray piece is given to the neighbouring edge it shares most mesh edges with, so that
/// every edge's area is connected.
void connect_triangle_areas(const std::vector<std::int32_t>& neighbor, std::int64_t num_faces, std::vector<std::int32_t>& label) {
  auto for_each_pair = [&](auto&& visit) {
    for (std::int64_t t = 0; t < num_faces; ++t) {
      for (int k = 0; k < 3; ++k) {
        const std::int32_t u = neighbor[static_cast<std::size_t>(3 * t + k)];
        if (u > t) visit(static_cast<std::int32_t>(t), u);
      }
    }
  };
  for (int pass = 0; pass < 8; ++pass) {
    UnionFind uf(static_cast<std::size_t>(num_faces));
    for_each_pair([&](std::int32_t a, std::int32_t b) {
      if (label[static_cast<std::size_t>(a)] == label[static_cast<std::size_t>(b)]) uf.unite(a, b);
    });
    std::vector<std::int64_t> size(static_cast<std::size_t>(num_faces), 0);
    for (std::int64_t t = 0; t < num_faces; ++t) ++size[static_cast<std::size_t>(uf.find(t))];
    std::vector<std::int64_t> largest(label.empty() ? 0 : static_cast<std::size_t>(*std::max_element(label.begin(), label.end())) + 1, -1);
    for (std::int64_t t = 0; t < num_faces; ++t) {
      const std::int64_t r = uf.find(t);
      std::int64_t& best = largest[static_cast<std::size_t>(label[static_cast<std::size_t>(t)])];
      if (best < 0 || size[static_cast<std::size_t>(r)] > size[static_cast<std::size_t>(best)]) best = r;
    }
    // Votes of each stray piece for its neighbours' labels.
    std::map<std::int64_t, std::map<std::int32_t, int>> votes;
    for_each_pair([&](std::int32_t a, std::int32_t b) {
      const std::int32_t la = label[static_cast<std::size_t>(a)], lb = label[static_cast<std::size_t>(b)];
      if (la == lb) return;
      const std::int64_t ra = uf.find(a), rb = uf.find(b);
      if (ra != largest[static_cast<std::size_t>(la)]) ++votes[ra][lb];
      if (rb != largest[static_cast<std::size_t>(lb)]) ++votes[rb][la];
    });
    if (votes.empty()) return;
    std::map<std::int64_t, std::int32_t> target;
    for (const auto& [piece, v] : votes) {
      target[piece] = std::max_element(v.begin(), v.end(), [](const auto& x, const auto& y) { return x.second < y.second; })->first;
    }
    for (std::int64_t t = 0; t < num_faces; ++t) {
      const auto it = target.find(uf.find(t));
      if (it != target.end()) label[static_cast<std::size_t>(t)] = it->second;
    }
  }
}

}  // namespace

Result<ReebGraph> reeb_graph(const Mesh& mesh, const Eigen::VectorXd& f) {
  if (f.size() != mesh.num_vertices()) {
    return Status(ErrorCode::kInvalidArgument, "Reeb graph: " + std::to_string(f.size()) + " values for " + std::to_string(mesh.num_vertices()) + " vertices");
  }
  if (mesh.empty()) return Status(ErrorCode::kDegenerateInput, "Reeb graph: empty mesh");
  if (!f.allFinite()) return Status(ErrorCode::kInvalidArgument, "Reeb graph: non-finite function value");
  if (mesh.triangles.minCoeff() < 0 || mesh.triangles.maxCoeff() >= mesh.num_vertices()) {
    return Status(ErrorCode::kInvalidArgument, "Reeb graph: a face index is out of range");
  }
  for (Eigen::Index t = 0; t < mesh.num_faces(); ++t) {
    const auto& c = mesh.triangles.row(t);
    if (c(0) == c(1) || c(1) == c(2) || c(0) == c(2)) return Status(ErrorCode::kDegenerateInput, "Reeb graph: face " + std::to_string(t) + " repeats a vertex");
  }
  Sweep sweep(mesh, f);
  TS_RETURN_IF_ERROR(sweep.status());
  TS_ASSIGN_OR_RETURN(ReebGraph g, sweep.run());
  connect_triangle_areas(sweep.neighbors(), mesh.num_faces(), g.triangle_edge);
  return g;
}

ReebSkeleton reeb_skeleton(const Mesh& mesh, const Eigen::VectorXd& f, const ReebGraph& graph, int samples) {
  ReebSkeleton s;
  samples = std::max(1, samples);
  for (const ReebEdge& e : graph.edges) {
    std::vector<Eigen::Vector3d> points;
    const ReebNode& a = graph.nodes[static_cast<std::size_t>(e.start)];
    const ReebNode& b = graph.nodes[static_cast<std::size_t>(e.end)];
    points.push_back(mesh.positions.row(a.vertex).transpose());
    std::vector<Eigen::Vector3d> sum(static_cast<std::size_t>(samples), Eigen::Vector3d::Zero());
    std::vector<int> count(static_cast<std::size_t>(samples), 0);
    const double span = b.value - a.value;
    for (std::size_t k = 0; k < e.vertices.size(); ++k) {
      const std::int32_t v = e.vertices[k];
      // Bins by value; when the edge spans no value range (ties), by sweep order.
      const double x = span > 0 ? (f(v) - a.value) / span : (static_cast<double>(k) + 0.5) / static_cast<double>(e.vertices.size());
      const int bin = std::clamp(static_cast<int>(x * samples), 0, samples - 1);
      sum[static_cast<std::size_t>(bin)] += mesh.positions.row(v).transpose();
      ++count[static_cast<std::size_t>(bin)];
    }
    for (int k = 0; k < samples; ++k) {
      if (count[static_cast<std::size_t>(k)] > 0) points.push_back(sum[static_cast<std::size_t>(k)] / count[static_cast<std::size_t>(k)]);
    }
    points.push_back(mesh.positions.row(b.vertex).transpose());
    s.edge_points.push_back(std::move(points));
  }
  return s;
}

}  // namespace turnstyle
