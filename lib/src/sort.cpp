// Sorting under the uniqueness constraint (§7.2.2) and multi-step assignment (§7.2.2.1).
//
// Choices made where the thesis is terse, for the multi-step loop:
// - Reliability of a query p with its current label is tested by (1) perturbation
//   persistence: p keeps its label when the function or the style likelihood is weighted ×10;
//   (2) swapping minimum: no exchange of p's label with another query's lowers the diagonal
//   cost of the whole labelling.
// - Among reliable queries the one with the smallest inverse diagonal cost is added to the
//   training set. The inverse problem swaps roles: the other queries, with their current
//   labels, become the training set, and the training shapes plus p are re-assigned to their
//   own labels. A shape of K' = T ∪ {p} whose style or function no shape of the inverse
//   training set carries cannot be placed by likelihoods; then one subproblem is solved per
//   such shape u — the placeable shapes plus u — and the inverse diagonal cost is the mean of
//   the subproblems' diagonal costs (each over the inverse training set and the subproblem).
// - The loop stops when no query is reliable; the last assignment is the result.
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "turnstyle/style.h"

namespace turnstyle {
namespace {

bool shares_exactly_one(const ShapeLabel& a, const ShapeLabel& b) {
  return a.complete() && b.complete() && ((a.style == b.style) != (a.function == b.function));
}

/// Running sums of the diagonal cost over ordered pairs: Σ d·[pair] and Σ [pair].
struct DiagonalSums {
  double sum = 0;
  double count = 0;
  double value() const { return count > 0 ? sum / count : std::numeric_limits<double>::quiet_NaN(); }
};

/// Contribution of shape a against all shapes in `members`, counted once per ordered pair (a, b).
DiagonalSums contribution(const Eigen::MatrixXd& d, const std::vector<ShapeLabel>& labels, const std::vector<int>& members, int a) {
  DiagonalSums s;
  for (int b : members) {
    if (b == a || !shares_exactly_one(labels[static_cast<std::size_t>(a)], labels[static_cast<std::size_t>(b)])) continue;
    s.sum += d(a, b);
    s.count += 1;
  }
  return s;
}

DiagonalSums diagonal_sums(const Eigen::MatrixXd& d, const std::vector<ShapeLabel>& labels, const std::vector<int>& members) {
  DiagonalSums total;
  for (int a : members) {
    const DiagonalSums c = contribution(d, labels, members, a);
    total.sum += c.sum;
    total.count += c.count;
  }
  return total;
}

bool compatible(const ShapeLabel& known, const ShapeLabel& candidate) {
  return (known.style < 0 || known.style == candidate.style) && (known.function < 0 || known.function == candidate.function);
}

/// Rows (queries with their likelihoods and what is known of them) assigned to distinct
/// columns of `pool` at cost −(wf·l_f + ws·l_s); a row gets −1 when no label fits it.
struct RowAssignment {
  std::vector<int> column;
  std::vector<double> cost;
};

Result<RowAssignment> assign_rows(std::span<const Likelihoods> lik, std::span<const ShapeLabel> known, std::span<const ShapeLabel> pool,
                                  double wf, double ws) {
  auto at = [](const Eigen::VectorXd& v, int i) { return i >= 0 && i < v.size() ? v(i) : 0.0; };
  const auto rows = static_cast<Eigen::Index>(known.size()), cols = static_cast<Eigen::Index>(pool.size());
  RowAssignment out{std::vector<int>(known.size(), -1), std::vector<double>(known.size(), 0.0)};
  if (rows == 0 || cols == 0) return out;
  Eigen::MatrixXd cost(rows, cols);
  Eigen::Matrix<bool, Eigen::Dynamic, Eigen::Dynamic> allowed(rows, cols);
  double largest = 0;
  for (Eigen::Index r = 0; r < rows; ++r) {
    const ShapeLabel& k = known[static_cast<std::size_t>(r)];
    const Likelihoods& l = lik[static_cast<std::size_t>(r)];
    for (Eigen::Index c = 0; c < cols; ++c) {
      const ShapeLabel& p = pool[static_cast<std::size_t>(c)];
      allowed(r, c) = compatible(k, p);
      cost(r, c) = -(wf * at(l.function, p.function) + ws * at(l.style, p.style));
      largest = std::max(largest, std::abs(cost(r, c)));
    }
  }
  const double forbidden = 4.0 * (largest + 1.0) * static_cast<double>(rows + cols + 1);
  for (Eigen::Index r = 0; r < rows; ++r) {
    for (Eigen::Index c = 0; c < cols; ++c) {
      if (!allowed(r, c)) cost(r, c) = forbidden;
    }
  }
  TS_ASSIGN_OR_RETURN(Assignment a, solve_assignment(cost));
  for (Eigen::Index r = 0; r < rows; ++r) {
    const int c = a.column_of_row[static_cast<std::size_t>(r)];
    if (c < 0 || !allowed(r, c)) continue;
    out.column[static_cast<std::size_t>(r)] = c;
    out.cost[static_cast<std::size_t>(r)] = cost(r, c);
  }
  return out;
}

/// Shared state of one sorting call: the distances, the input labels (what is known of every
/// shape) and the options.
class Sorter {
 public:
  Sorter(const Eigen::MatrixXd& d, std::span<const ShapeLabel> known, int styles, int functions, const SortOptions& options)
      : d_(d), known_(known.begin(), known.end()), styles_(styles), functions_(functions), options_(options) {}

  /// Likelihoods of each query against `training` (shape indices), labelled by `labels`.
  Result<std::vector<Likelihoods>> likelihoods(const std::vector<int>& queries, const std::vector<int>& training,
                                               const std::vector<ShapeLabel>& labels) const {
    std::vector<ShapeLabel> training_labels;
    for (int t : training) training_labels.push_back(labels[static_cast<std::size_t>(t)]);
    std::vector<Likelihoods> out;
    Eigen::VectorXd row(static_cast<Eigen::Index>(training.size()));
    for (int q : queries) {
      for (std::size_t t = 0; t < training.size(); ++t) row(static_cast<Eigen::Index>(t)) = d_(q, training[t]);
      TS_ASSIGN_OR_RETURN(Likelihoods l, label_likelihoods(row, training_labels, styles_, functions_));
      out.push_back(std::move(l));
    }
    return out;
  }

  /// Assigns `queries` to distinct labels of `pool` with cost −(wf·l_f + ws·l_s), honouring
  /// what is known of each query. Writes labels (unassigned queries keep their known part)
  /// and, if given, the result's costs and fallback flags.
  Status assign(const std::vector<int>& queries, const std::vector<Likelihoods>& lik, const std::vector<ShapeLabel>& pool,
                double wf, double ws, std::vector<ShapeLabel>& labels, SortResult* result = nullptr) const {
    std::vector<ShapeLabel> known;
    for (int q : queries) known.push_back(known_[static_cast<std::size_t>(q)]);
    TS_ASSIGN_OR_RETURN(RowAssignment a, assign_rows(lik, known, pool, wf, ws));
    for (std::size_t r = 0; r < queries.size(); ++r) {
      const auto q = static_cast<std::size_t>(queries[r]);
      const int c = a.column[r];
      labels[q] = c >= 0 ? pool[static_cast<std::size_t>(c)] : known_[q];
      if (result != nullptr) {
        result->cost[q] = c >= 0 ? a.cost[r] : 0.0;
        result->style_by_neighbour[q] = known_[q].style < 0 && lik[r].style_by_neighbour;
        result->function_by_neighbour[q] = known_[q].function < 0 && lik[r].function_by_neighbour;
      }
    }
    return Status();
  }

  /// Free labels: every (style, function) that no completely labelled input shape carries.
  std::vector<ShapeLabel> free_labels() const {
    std::vector<bool> used(static_cast<std::size_t>(styles_) * static_cast<std::size_t>(functions_), false);
    for (const ShapeLabel& l : options_.unavailable) {
      if (l.style >= 0 && l.style < styles_ && l.function >= 0 && l.function < functions_) {
        used[static_cast<std::size_t>(l.style) * static_cast<std::size_t>(functions_) + static_cast<std::size_t>(l.function)] = true;
      }
    }
    for (const ShapeLabel& l : known_) {
      if (l.complete()) used[static_cast<std::size_t>(l.style) * static_cast<std::size_t>(functions_) + static_cast<std::size_t>(l.function)] = true;
    }
    std::vector<ShapeLabel> pool;
    for (int s = 0; s < styles_; ++s) {
      for (int f = 0; f < functions_; ++f) {
        if (!used[static_cast<std::size_t>(s) * static_cast<std::size_t>(functions_) + static_cast<std::size_t>(f)]) pool.push_back({s, f});
      }
    }
    return pool;
  }

  /// Inverse diagonal cost of query p (see the comment at the top of this file).
  Result<double> inverse_diagonal_cost(int p, const std::vector<int>& training, const std::vector<int>& queries,
                                       const std::vector<ShapeLabel>& labels) const {
    std::vector<int> inverse_training;
    for (int q : queries) {
      if (q != p && labels[static_cast<std::size_t>(q)].complete()) inverse_training.push_back(q);
    }
    std::vector<int> inverse_queries = training;
    inverse_queries.push_back(p);
    std::vector<bool> has_style(static_cast<std::size_t>(styles_), false), has_function(static_cast<std::size_t>(functions_), false);
    for (int t : inverse_training) {
      has_style[static_cast<std::size_t>(labels[static_cast<std::size_t>(t)].style)] = true;
      has_function[static_cast<std::size_t>(labels[static_cast<std::size_t>(t)].function)] = true;
    }
    std::vector<int> placeable, unplaceable;
    for (int q : inverse_queries) {
      const ShapeLabel& l = labels[static_cast<std::size_t>(q)];
      (has_style[static_cast<std::size_t>(l.style)] && has_function[static_cast<std::size_t>(l.function)] ? placeable : unplaceable).push_back(q);
    }
    std::vector<std::vector<int>> subproblems;
    if (unplaceable.empty()) subproblems.push_back(placeable);
    for (int u : unplaceable) {
      subproblems.push_back(placeable);
      subproblems.back().push_back(u);
    }
    double total = 0;
    int counted = 0;
    std::vector<ShapeLabel> trial = labels;
    for (const std::vector<int>& sub : subproblems) {
      std::vector<ShapeLabel> pool;
      for (int q : sub) pool.push_back(labels[static_cast<std::size_t>(q)]);
      TS_ASSIGN_OR_RETURN(std::vector<Likelihoods> lik, likelihoods(sub, inverse_training, labels));
      TS_RETURN_IF_ERROR(assign(sub, lik, pool, options_.function_weight, options_.style_weight, trial));
      std::vector<int> members = inverse_training;
      members.insert(members.end(), sub.begin(), sub.end());
      const double dc = diagonal_sums(d_, trial, members).value();
      for (int q : sub) trial[static_cast<std::size_t>(q)] = labels[static_cast<std::size_t>(q)];
      if (std::isnan(dc)) continue;
      total += dc;
      ++counted;
    }
    return counted > 0 ? total / counted : std::numeric_limits<double>::infinity();
  }

  /// True when no exchange of p's label with another query's lowers the diagonal cost.
  bool swapping_minimum(int p, const std::vector<int>& queries, std::vector<ShapeLabel>& labels, const std::vector<int>& all) const {
    const DiagonalSums base = diagonal_sums(d_, labels, all);
    const double tolerance = 1e-12 * std::max(1.0, std::abs(base.sum));
    for (int q : queries) {
      const auto sp = static_cast<std::size_t>(p), sq = static_cast<std::size_t>(q);
      if (q == p || !labels[sq].complete() || !compatible(known_[sp], labels[sq]) || !compatible(known_[sq], labels[sp])) continue;
      // Only pairs that involve p or q change.
      auto local = [&] {
        DiagonalSums s = contribution(d_, labels, all, p), t = contribution(d_, labels, all, q);
        const double pair = shares_exactly_one(labels[sp], labels[sq]) ? 1.0 : 0.0;  // (p, q) is in both
        return DiagonalSums{2 * (s.sum + t.sum - pair * d_(p, q)), 2 * (s.count + t.count - pair)};
      };
      const DiagonalSums before = local();
      std::swap(labels[sp], labels[sq]);
      const DiagonalSums after = local();
      std::swap(labels[sp], labels[sq]);
      const DiagonalSums swapped{base.sum - before.sum + after.sum, base.count - before.count + after.count};
      if (swapped.count > 0 && swapped.sum * base.count < base.sum * swapped.count - tolerance * swapped.count) return false;
    }
    return true;
  }

  Result<SortResult> run() const {
    const int n = static_cast<int>(known_.size());
    std::vector<int> training, queries, all(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
      all[static_cast<std::size_t>(i)] = i;
      (known_[static_cast<std::size_t>(i)].complete() ? training : queries).push_back(i);
    }
    const std::vector<ShapeLabel> pool = free_labels();
    SortResult result;
    result.labels = known_;
    result.cost.assign(static_cast<std::size_t>(n), 0.0);
    result.style_by_neighbour.assign(static_cast<std::size_t>(n), false);
    result.function_by_neighbour.assign(static_cast<std::size_t>(n), false);
    TS_ASSIGN_OR_RETURN(std::vector<Likelihoods> lik, likelihoods(queries, training, result.labels));
    TS_RETURN_IF_ERROR(assign(queries, lik, pool, options_.function_weight, options_.style_weight, result.labels, &result));
    const auto unplaced = std::count_if(queries.begin(), queries.end(), [&](int q) { return !result.labels[static_cast<std::size_t>(q)].complete(); });
    if (unplaced > 0) {
      return Status(ErrorCode::kInvalidArgument,
                    "sorting: " + std::to_string(unplaced) + " of " + std::to_string(queries.size()) + " shapes cannot get a label: " +
                        std::to_string(pool.size()) + " of the " + std::to_string(styles_) + " styles × " + std::to_string(functions_) +
                        " functions are free (carried by no training shape), and each shape needs a free one that fits what is known of it");
    }
    result.steps = 1;
    if (!options_.multistep) return result;

    std::vector<ShapeLabel> pool_left = pool;
    while (result.steps < options_.max_steps && !queries.empty()) {
      std::vector<ShapeLabel> heavy_function = result.labels, heavy_style = result.labels;
      TS_RETURN_IF_ERROR(assign(queries, lik, pool_left, 10 * options_.function_weight, options_.style_weight, heavy_function));
      TS_RETURN_IF_ERROR(assign(queries, lik, pool_left, options_.function_weight, 10 * options_.style_weight, heavy_style));
      int best = -1;
      double best_cost = std::numeric_limits<double>::infinity();
      std::vector<ShapeLabel> labels = result.labels;
      for (int p : queries) {
        const auto sp = static_cast<std::size_t>(p);
        if (!labels[sp].complete() || heavy_function[sp] != labels[sp] || heavy_style[sp] != labels[sp]) continue;
        if (!swapping_minimum(p, queries, labels, all)) continue;
        TS_ASSIGN_OR_RETURN(double idc, inverse_diagonal_cost(p, training, queries, labels));
        if (idc < best_cost) best_cost = idc, best = p;
      }
      if (best < 0) break;
      // Freeze the most reliable query with its label and re-assign the rest.
      training.push_back(best);
      queries.erase(std::find(queries.begin(), queries.end(), best));
      pool_left.erase(std::find(pool_left.begin(), pool_left.end(), result.labels[static_cast<std::size_t>(best)]));
      result.added.push_back(best);
      TS_ASSIGN_OR_RETURN(lik, likelihoods(queries, training, result.labels));
      TS_RETURN_IF_ERROR(assign(queries, lik, pool_left, options_.function_weight, options_.style_weight, result.labels, &result));
      ++result.steps;
    }
    return result;
  }

 private:
  const Eigen::MatrixXd& d_;
  std::vector<ShapeLabel> known_;
  int styles_, functions_;
  SortOptions options_;
};

}  // namespace

Result<LabelAssignment> assign_labels(std::span<const Likelihoods> likelihoods, std::span<const ShapeLabel> known,
                                      std::span<const ShapeLabel> pool, const SortOptions& options) {
  if (likelihoods.size() != known.size()) return Status(ErrorCode::kInvalidArgument, "assign_labels: one likelihood per query needed");
  if (!(options.style_weight >= 0) || !(options.function_weight >= 0)) return Status(ErrorCode::kInvalidArgument, "assign_labels: negative weight");
  for (const Likelihoods& l : likelihoods) {
    if (!l.style.allFinite() || !l.function.allFinite()) return Status(ErrorCode::kInvalidArgument, "assign_labels: non-finite likelihood");
  }
  TS_ASSIGN_OR_RETURN(RowAssignment a, assign_rows(likelihoods, known, pool, options.function_weight, options.style_weight));
  LabelAssignment out;
  std::size_t unplaced = 0;
  for (std::size_t r = 0; r < known.size(); ++r) {
    unplaced += a.column[r] < 0;
    out.labels.push_back(a.column[r] >= 0 ? pool[static_cast<std::size_t>(a.column[r])] : known[r]);
    out.cost.push_back(a.cost[r]);
  }
  if (unplaced > 0) {
    return Status(ErrorCode::kInvalidArgument, "sorting: " + std::to_string(unplaced) + " of " + std::to_string(known.size()) +
                                                   " shapes cannot get a label: " + std::to_string(pool.size()) +
                                                   " labels are free, and each shape needs a distinct one that fits what is known of it");
  }
  return out;
}

double diagonal_cost(const Eigen::MatrixXd& distances, std::span<const ShapeLabel> labels) {
  std::vector<int> all(labels.size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
  return diagonal_sums(distances, std::vector<ShapeLabel>(labels.begin(), labels.end()), all).value();
}

Result<SortResult> sort_shapes(const Eigen::MatrixXd& distances, std::span<const ShapeLabel> labels, int styles, int functions,
                               const SortOptions& options) {
  const auto n = static_cast<Eigen::Index>(labels.size());
  if (styles < 1 || functions < 1) return Status(ErrorCode::kInvalidArgument, "sorting needs at least one style and one function");
  if (distances.rows() != n || distances.cols() != n) {
    return Status(ErrorCode::kInvalidArgument, "sorting: distances are " + std::to_string(distances.rows()) + " × " +
                                                   std::to_string(distances.cols()) + " for " + std::to_string(n) + " shapes");
  }
  if (!distances.allFinite()) return Status(ErrorCode::kInvalidArgument, "sorting: non-finite distance");
  if (!(options.style_weight >= 0) || !(options.function_weight >= 0)) return Status(ErrorCode::kInvalidArgument, "sorting: negative weight");
  for (const ShapeLabel& l : labels) {
    if (l.style < kUnknownLabel || l.style >= styles || l.function < kUnknownLabel || l.function >= functions) {
      return Status(ErrorCode::kInvalidArgument, "sorting: label outside the label space");
    }
  }
  std::vector<bool> used(static_cast<std::size_t>(styles) * static_cast<std::size_t>(functions), false);
  for (const ShapeLabel& l : labels) {
    if (!l.complete()) continue;
    const std::size_t slot = static_cast<std::size_t>(l.style) * static_cast<std::size_t>(functions) + static_cast<std::size_t>(l.function);
    if (used[slot]) {
      return Status(ErrorCode::kInvalidArgument, "sorting: two training shapes carry the label (" + std::to_string(l.style) + ", " +
                                                     std::to_string(l.function) + ")");
    }
    used[slot] = true;
  }
  return Sorter(distances, labels, styles, functions, options).run();
}

}  // namespace turnstyle
