#include "turnstyle/spectral/ordering.h"

#include <Eigen/OrderingMethods>
#include <algorithm>
#include <numeric>

#include "turnstyle/base/parallel.h"

namespace turnstyle {
namespace {

/// The pattern of A without its diagonal, as adjacency lists (A symmetric, either storage).
struct Graph {
  std::vector<int> start;  // n + 1
  std::vector<int> adj;
  int size() const { return static_cast<int>(start.size()) - 1; }
};

Graph graph_of(const SparseMatrix& A) {
  const int n = static_cast<int>(A.cols());
  std::vector<std::vector<int>> lists(static_cast<std::size_t>(n));
  for (int j = 0; j < n; ++j) {
    for (SparseMatrix::InnerIterator it(A, j); it; ++it) {
      const int i = static_cast<int>(it.row());
      if (i == j) continue;
      lists[static_cast<std::size_t>(i)].push_back(j);
      lists[static_cast<std::size_t>(j)].push_back(i);
    }
  }
  Graph g;
  g.start.assign(static_cast<std::size_t>(n) + 1, 0);
  for (int v = 0; v < n; ++v) {
    auto& l = lists[static_cast<std::size_t>(v)];
    std::sort(l.begin(), l.end());
    l.erase(std::unique(l.begin(), l.end()), l.end());
    g.start[static_cast<std::size_t>(v) + 1] = g.start[static_cast<std::size_t>(v)] + static_cast<int>(l.size());
  }
  g.adj.reserve(static_cast<std::size_t>(g.start.back()));
  for (auto& l : lists) g.adj.insert(g.adj.end(), l.begin(), l.end());
  return g;
}

/// Nested dissection state: `owner[v]` names the part v currently belongs to, so a
/// breadth-first search can stay inside its part without copying the graph.
class Dissection {
 public:
  Dissection(const Graph& g, int leaf_size)
      : g_(g), leaf_(std::max(leaf_size, 8)), owner_(static_cast<std::size_t>(g.size()), 0),
        level_(static_cast<std::size_t>(g.size()), -1), new_of_old_(static_cast<std::size_t>(g.size()), -1),
        local_(static_cast<std::size_t>(g.size()), 0) {}

  std::vector<int> run() {
    std::vector<int> all(static_cast<std::size_t>(g_.size()));
    std::iota(all.begin(), all.end(), 0);
    struct Part {
      std::vector<int> vertices;
      int end;  // the part takes positions [end − size, end)
    };
    std::vector<Part> stack;
    stack.push_back({std::move(all), g_.size()});
    while (!stack.empty()) {
      Part part = std::move(stack.back());
      stack.pop_back();
      const int id = ++parts_;
      for (int v : part.vertices) owner_[static_cast<std::size_t>(v)] = id;
      if (static_cast<int>(part.vertices.size()) <= leaf_) {
        order_leaf(part.vertices, part.end);
        continue;
      }
      // Levels from a pseudo-peripheral vertex (a few sweeps of "restart from the farthest").
      int depth = bfs(part.vertices.front(), id);
      if (reached_ < part.vertices.size()) {  // disconnected: split off what the search reached
        std::vector<int> near, far;
        for (int v : part.vertices) (level_[static_cast<std::size_t>(v)] >= 0 ? near : far).push_back(v);
        const int near_size = static_cast<int>(near.size());
        stack.push_back({std::move(far), part.end - near_size});
        stack.push_back({std::move(near), part.end});
        continue;
      }
      for (int sweep = 0; sweep < 4; ++sweep) {
        const int d = bfs(farthest(part.vertices, depth), id);  // never shallower
        if (d <= depth) break;
        depth = d;
      }
      split(part.vertices, depth, part.end, stack);
    }
    return std::move(new_of_old_);
  }

 private:
  /// Breadth-first levels inside part `id` from `root`; returns the deepest level.
  int bfs(int root, int id) {
    for (int v : queue_) level_[static_cast<std::size_t>(v)] = -1;
    queue_.clear();
    queue_.push_back(root);
    level_[static_cast<std::size_t>(root)] = 0;
    int depth = 0;
    for (std::size_t head = 0; head < queue_.size(); ++head) {
      const int v = queue_[head];
      const int lv = level_[static_cast<std::size_t>(v)];
      depth = std::max(depth, lv);
      for (int e = g_.start[static_cast<std::size_t>(v)]; e < g_.start[static_cast<std::size_t>(v) + 1]; ++e) {
        const int w = g_.adj[static_cast<std::size_t>(e)];
        if (owner_[static_cast<std::size_t>(w)] != id || level_[static_cast<std::size_t>(w)] >= 0) continue;
        level_[static_cast<std::size_t>(w)] = lv + 1;
        queue_.push_back(w);
      }
    }
    reached_ = queue_.size();
    return depth;
  }

  /// The vertex of least degree on the deepest level (George and Liu's choice).
  int farthest(const std::vector<int>& vertices, int depth) const {
    int best = -1, best_degree = 0;
    for (int v : vertices) {
      if (level_[static_cast<std::size_t>(v)] != depth) continue;
      const int d = g_.start[static_cast<std::size_t>(v) + 1] - g_.start[static_cast<std::size_t>(v)];
      if (best < 0 || d < best_degree) best = v, best_degree = d;
    }
    return best;
  }

  /// Splits a connected part at the smallest level that leaves at least 40 % on each side
  /// (the median level if none does), keeping in the separator only the vertices with a
  /// neighbour on one side of it (the side that gives the smaller separator).
  template <class Stack>
  void split(const std::vector<int>& vertices, int depth, int end, Stack& stack) {
    std::vector<int> count(static_cast<std::size_t>(depth) + 1, 0);
    for (int v : vertices) ++count[static_cast<std::size_t>(level_[static_cast<std::size_t>(v)])];
    const int size = static_cast<int>(vertices.size());
    int chosen = -1, below = 0, median = -1;
    for (int m = 0; m <= depth; ++m) {
      const int c = count[static_cast<std::size_t>(m)];
      const int above = size - below - c;
      if (median < 0 && below + c >= size / 2) median = m;
      if (m > 0 && m < depth && 5 * std::min(below, above) >= 2 * size &&
          (chosen < 0 || c < count[static_cast<std::size_t>(chosen)])) {
        chosen = m;
      }
      below += c;
    }
    if (chosen < 0) chosen = std::clamp(median, 0, depth - 1);  // depth ≥ 1: the part is connected, > 8 vertices
    // The level separates; either of its two thinnings (the vertices touching the level above,
    // or those touching the level below) still does. Keep the smaller.
    auto touches = [&](int v, int level) {
      for (int e = g_.start[static_cast<std::size_t>(v)]; e < g_.start[static_cast<std::size_t>(v) + 1]; ++e) {
        const int w = g_.adj[static_cast<std::size_t>(e)];
        if (owner_[static_cast<std::size_t>(w)] == owner_[static_cast<std::size_t>(v)] && level_[static_cast<std::size_t>(w)] == level) return true;
      }
      return false;
    };
    int touching_upper = 0, touching_lower = 0;
    for (int v : vertices) {
      if (level_[static_cast<std::size_t>(v)] != chosen) continue;
      touching_upper += touches(v, chosen + 1);
      touching_lower += touches(v, chosen - 1);
    }
    const bool keep_upper_side = chosen == 0 || touching_upper <= touching_lower;
    std::vector<int> lower, upper, separator;
    for (int v : vertices) {
      const int lv = level_[static_cast<std::size_t>(v)];
      if (lv < chosen) lower.push_back(v);
      else if (lv > chosen) upper.push_back(v);
      else if (keep_upper_side) (touches(v, chosen + 1) ? separator : lower).push_back(v);
      else (touches(v, chosen - 1) ? separator : upper).push_back(v);
    }
    int at = end - static_cast<int>(separator.size());
    for (std::size_t i = 0; i < separator.size(); ++i) new_of_old_[static_cast<std::size_t>(separator[i])] = at + static_cast<int>(i);
    const int lower_size = static_cast<int>(lower.size());
    stack.push_back({std::move(upper), at - lower_size});
    stack.push_back({std::move(lower), at});
  }

  /// Approximate minimum degree on the subgraph a small part induces.
  void order_leaf(const std::vector<int>& vertices, int end) {
    const int m = static_cast<int>(vertices.size());
    if (m == 0) return;
    for (int i = 0; i < m; ++i) local_[static_cast<std::size_t>(vertices[static_cast<std::size_t>(i)])] = i;
    std::vector<Eigen::Triplet<double>> entries;
    const int id = owner_[static_cast<std::size_t>(vertices.front())];
    for (int i = 0; i < m; ++i) {
      const int v = vertices[static_cast<std::size_t>(i)];
      entries.emplace_back(i, i, 1.0);
      for (int e = g_.start[static_cast<std::size_t>(v)]; e < g_.start[static_cast<std::size_t>(v) + 1]; ++e) {
        const int w = g_.adj[static_cast<std::size_t>(e)];
        if (owner_[static_cast<std::size_t>(w)] == id) entries.emplace_back(i, local_[static_cast<std::size_t>(w)], 1.0);
      }
    }
    SparseMatrix sub(m, m);
    sub.setFromTriplets(entries.begin(), entries.end());
    Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> old_of_new;
    Eigen::AMDOrdering<int>()(sub, old_of_new);
    const int first = end - m;
    for (int p = 0; p < m; ++p) new_of_old_[static_cast<std::size_t>(vertices[static_cast<std::size_t>(old_of_new.indices()[p])])] = first + p;
  }

  const Graph& g_;
  const int leaf_;
  std::vector<int> owner_, level_, new_of_old_, queue_, local_;
  std::size_t reached_ = 0;
  int parts_ = 0;
};

Status check_square(const SparseMatrix& A) {
  if (A.rows() != A.cols()) return Status(ErrorCode::kInvalidArgument, "ordering: the matrix is not square");
  return Status();
}

}  // namespace

Result<std::vector<int>> nested_dissection_order(const SparseMatrix& A, int leaf_size) {
  TS_RETURN_IF_ERROR(check_square(A));
  const Graph g = graph_of(A);
  return Dissection(g, leaf_size).run();
}

Result<std::vector<int>> minimum_degree_order(const SparseMatrix& A) {
  TS_RETURN_IF_ERROR(check_square(A));
  Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> old_of_new;
  Eigen::AMDOrdering<int>()(A, old_of_new);
  std::vector<int> new_of_old(static_cast<std::size_t>(A.rows()));
  for (int p = 0; p < static_cast<int>(A.rows()); ++p) new_of_old[static_cast<std::size_t>(old_of_new.indices()[p])] = p;
  return new_of_old;
}

Result<std::vector<int>> fill_reducing_order(const SparseMatrix& A, unsigned threads) {
  TS_RETURN_IF_ERROR(check_square(A));
  // The two candidates are independent: ordered and measured side by side.
  std::vector<int> order[2];
  long long fill[2] = {0, 0};
  TS_RETURN_IF_ERROR(parallel_for(2, threads, [&](std::size_t i) -> Status {
    TS_ASSIGN_OR_RETURN(order[i], i == 0 ? nested_dissection_order(A) : minimum_degree_order(A));
    TS_ASSIGN_OR_RETURN(const SparseMatrix permuted, permute_symmetric(A, order[i]));
    TS_ASSIGN_OR_RETURN(fill[i], cholesky_factor_nonzeros(permuted));
    return Status();
  }));
  return fill[0] <= fill[1] ? std::move(order[0]) : std::move(order[1]);
}

Result<SparseMatrix> permute_symmetric(const SparseMatrix& A, std::span<const int> new_of_old) {
  TS_RETURN_IF_ERROR(check_square(A));
  if (new_of_old.size() != static_cast<std::size_t>(A.rows())) {
    return Status(ErrorCode::kInvalidArgument, "permute_symmetric: " + std::to_string(new_of_old.size()) + " positions for " +
                                                   std::to_string(A.rows()) + " rows");
  }
  std::vector<bool> taken(new_of_old.size(), false);
  for (int p : new_of_old) {
    if (p < 0 || static_cast<std::size_t>(p) >= taken.size() || taken[static_cast<std::size_t>(p)]) {
      return Status(ErrorCode::kInvalidArgument, "permute_symmetric: not a permutation (position " + std::to_string(p) + ")");
    }
    taken[static_cast<std::size_t>(p)] = true;
  }
  std::vector<Eigen::Triplet<double>> entries;
  entries.reserve(static_cast<std::size_t>(A.nonZeros()));
  for (int j = 0; j < A.outerSize(); ++j) {
    for (SparseMatrix::InnerIterator it(A, j); it; ++it) {
      entries.emplace_back(new_of_old[static_cast<std::size_t>(it.row())], new_of_old[static_cast<std::size_t>(j)], it.value());
    }
  }
  SparseMatrix P(A.rows(), A.cols());
  P.setFromTriplets(entries.begin(), entries.end());
  return P;
}

Result<long long> cholesky_factor_nonzeros(const SparseMatrix& A) {
  TS_RETURN_IF_ERROR(check_square(A));
  // Row k of the factor is the union of the elimination-tree paths from the nonzeros of
  // A(0:k−1, k) up to k (Liu's row-subtree characterization); marking visited nodes per row
  // counts each nonzero once.
  const int n = static_cast<int>(A.cols());
  std::vector<int> parent(static_cast<std::size_t>(n), -1), mark(static_cast<std::size_t>(n), -1);
  long long nonzeros = n;  // the diagonal
  for (int k = 0; k < n; ++k) {
    mark[static_cast<std::size_t>(k)] = k;
    for (SparseMatrix::InnerIterator it(A, k); it; ++it) {
      for (int i = static_cast<int>(it.row()); i < k && mark[static_cast<std::size_t>(i)] != k; i = parent[static_cast<std::size_t>(i)]) {
        if (parent[static_cast<std::size_t>(i)] < 0) parent[static_cast<std::size_t>(i)] = k;
        mark[static_cast<std::size_t>(i)] = k;
        ++nonzeros;
      }
    }
  }
  return nonzeros;
}

}  // namespace turnstyle
