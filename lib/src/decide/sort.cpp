// Sorting under the uniqueness constraint (§7.2.2) and multi-step assignment (§7.2.2.1).
//
// Choices made where the thesis is terse, for the multi-step loop:
// - Reliability of a query p with its current label is tested by (1) perturbation
//   persistence: p keeps its label when the function or the style likelihood is weighted ×10;
//   (2) swapping minimum: no exchange of p's label with another query's lowers the diagonal
//   cost of the whole labelling.
// - Among reliable queries the one with the smallest inverse diagonal cost is added to the
//   training set. The inverse problem swaps roles: the other queries, with their current
//   labels, become the training set, and the training shapes plus p are the inverse queries.
//   A shape of K' = T ∪ {p} whose style or function no shape of the inverse training set
//   carries cannot be placed by likelihoods; then one subproblem is formed per such shape u
//   — the placeable shapes plus u — and the inverse diagonal cost is the mean of the
//   subproblems' diagonal costs (each over the inverse training set and the subproblem).
// - In an inverse subproblem a shape given with its whole label (an input training shape)
//   keeps it; the rows assigned from likelihoods against the inverse training set are the
//   others (p and the queries the loop added), over the columns of their own labels. Measured
//   against the alternatives (docs/results.md): every row free is worse on the real chess sets
//   (multi-step outline 1.20 against 0.93 mean mismatches per run, 3D 1.93 against 1.60);
//   every row held (no assignment) is worse on the synthetic ones (outline 2.1 against 1.3).
// - Inverse diagonal costs of different queries are often exactly equal; a tie (within 1e-12
//   relative) goes to the first query, so the choice does not depend on rounding.
// - The loop stops when no query is reliable; the last assignment is the result.
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "turnstyle/base/parallel.h"
#include "turnstyle/decide/style.h"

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

/// Sums over the completely labelled shapes b ≠ a of d(a, b), per style and per function of
/// b, for every shape a: with them the contribution of a under a label exchange is O(1).
/// Complete labels are distinct (the sorting invariant), so shape_of[(s, f)] is the one shape
/// carrying (s, f), or −1.
class ExchangeTable {
 public:
  ExchangeTable(const Eigen::MatrixXd& d, const std::vector<ShapeLabel>& labels, int styles, int functions)
      : d_(d), labels_(labels), functions_(functions) {
    const auto n = static_cast<Eigen::Index>(labels.size());
    style_sum_ = Eigen::MatrixXd::Zero(n, styles);
    function_sum_ = Eigen::MatrixXd::Zero(n, functions);
    style_count_ = Eigen::MatrixXd::Zero(n, styles);
    function_count_ = Eigen::MatrixXd::Zero(n, functions);
    shape_of_.assign(static_cast<std::size_t>(styles) * static_cast<std::size_t>(functions), -1);
    for (Eigen::Index b = 0; b < n; ++b) {
      const ShapeLabel& l = labels[static_cast<std::size_t>(b)];
      if (!l.complete()) continue;
      shape_of_[slot(l)] = static_cast<int>(b);
      for (Eigen::Index a = 0; a < n; ++a) {
        if (a == b) continue;
        style_sum_(a, l.style) += d(a, b);
        style_count_(a, l.style) += 1;
        function_sum_(a, l.function) += d(a, b);
        function_count_(a, l.function) += 1;
      }
    }
  }

  /// contribution() of shape a (against every shape) when it carries `label_a` and shape
  /// `other` carries `label_other`, every other shape its label (an exchange, unapplied).
  DiagonalSums exchanged(int a, const ShapeLabel& label_a, int other, const ShapeLabel& label_other) const {
    // Σ over b ≠ a of [exactly one of style, function shared] = [style] + [function] − 2 [both].
    DiagonalSums s{style_sum_(a, label_a.style) + function_sum_(a, label_a.function),
                   style_count_(a, label_a.style) + function_count_(a, label_a.function)};
    const int same = shape_of_[slot(label_a)];
    if (same >= 0 && same != a) s.sum -= 2 * d_(a, same), s.count -= 2;
    // Shape `other`: its own label's term out, the exchanged label's in.
    const double was = shares_exactly_one(label_a, labels_[static_cast<std::size_t>(other)]) ? 1.0 : 0.0;
    const double now = shares_exactly_one(label_a, label_other) ? 1.0 : 0.0;
    s.sum += (now - was) * d_(a, other);
    s.count += now - was;
    return s;
  }

 private:
  std::size_t slot(const ShapeLabel& l) const {
    return static_cast<std::size_t>(l.style) * static_cast<std::size_t>(functions_) + static_cast<std::size_t>(l.function);
  }
  const Eigen::MatrixXd& d_;
  const std::vector<ShapeLabel>& labels_;
  int functions_;
  Eigen::MatrixXd style_sum_, function_sum_, style_count_, function_count_;
  std::vector<int> shape_of_;
};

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
/// shape) and the options. Likelihoods read the function and the style distances each for its
/// side; the diagonal costs of the multi-step loop read their mean (the one matrix when both
/// are the same).
class Sorter {
 public:
  Sorter(const Eigen::MatrixXd& function_d, const Eigen::MatrixXd& style_d, std::span<const ShapeLabel> known, int styles, int functions,
         const SortOptions& options)
      : function_d_(function_d),
        style_d_(style_d),
        // Only the multi-step loop reads the mean: a single-step sort does not allocate it.
        mean_d_(&function_d == &style_d || !options.multistep ? Eigen::MatrixXd() : Eigen::MatrixXd(0.5 * (function_d + style_d))),
        d_(&function_d == &style_d || !options.multistep ? function_d : mean_d_),
        known_(known.begin(), known.end()),
        styles_(styles),
        functions_(functions),
        options_(options) {}

  /// Likelihoods of each query against `training` (shape indices), labelled by `labels`.
  Result<std::vector<Likelihoods>> likelihoods(const std::vector<int>& queries, const std::vector<int>& training,
                                               const std::vector<ShapeLabel>& labels) const {
    std::vector<ShapeLabel> training_labels;
    for (int t : training) training_labels.push_back(labels[static_cast<std::size_t>(t)]);
    auto rows_of = [&](const Eigen::MatrixXd& d) {
      Eigen::MatrixXd rows(static_cast<Eigen::Index>(queries.size()), static_cast<Eigen::Index>(training.size()));
      for (std::size_t q = 0; q < queries.size(); ++q) {
        for (std::size_t t = 0; t < training.size(); ++t) rows(static_cast<Eigen::Index>(q), static_cast<Eigen::Index>(t)) = d(queries[q], training[t]);
      }
      return rows;
    };
    const Eigen::MatrixXd function_rows = rows_of(function_d_);
    if (&function_d_ == &style_d_) return label_likelihoods_per_row(function_rows, training_labels, styles_, functions_);
    return label_likelihoods_per_row(function_rows, rows_of(style_d_), training_labels, styles_, functions_);
  }

  /// Assigns `queries` to distinct labels of `pool` with cost −(wf·l_f + ws·l_s), honouring
  /// what is known of each query. Writes labels (unassigned queries keep their known part)
  /// and, if given, the result's costs and fallback flags.
  Status assign(const std::vector<int>& queries, std::span<const Likelihoods> lik, const std::vector<ShapeLabel>& pool,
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
    // Only the free rows of a subproblem are assigned: a shape given with its whole label
    // keeps it (it can take no other column), so the free rows share the columns of their
    // own labels. Their likelihoods are computed once: free placeable shapes first, then the
    // free unplaceable ones in order.
    auto is_free = [&](int q) { return !known_[static_cast<std::size_t>(q)].complete(); };
    std::vector<int> rows;
    for (int q : placeable) {
      if (is_free(q)) rows.push_back(q);
    }
    const std::size_t free_placeable = rows.size();
    for (int u : unplaceable) {
      if (is_free(u)) rows.push_back(u);
    }
    std::vector<Likelihoods> lik;
    if (!rows.empty()) {
      TS_ASSIGN_OR_RETURN(lik, likelihoods(rows, inverse_training, labels));
    }
    std::vector<ShapeLabel> trial = labels, pool;
    // Assigns the free placeable shapes, and the free unplaceable shape rows[extra] when
    // extra < rows.size() (its likelihoods moved next to theirs for the call), in trial.
    auto solve = [&](std::size_t extra) -> Status {
      std::vector<int> sub(rows.begin(), rows.begin() + static_cast<std::ptrdiff_t>(free_placeable));
      if (extra < rows.size()) sub.push_back(rows[extra]);
      if (sub.empty()) return Status();
      pool.clear();
      for (int q : sub) pool.push_back(labels[static_cast<std::size_t>(q)]);
      const bool move = extra < rows.size() && extra > free_placeable;
      if (move) std::swap(lik[free_placeable], lik[extra]);
      const Status st = assign(sub, std::span<const Likelihoods>(lik.data(), sub.size()), pool, options_.function_weight,
                               options_.style_weight, trial);
      if (move) std::swap(lik[free_placeable], lik[extra]);
      return st;
    };
    // Diagonal sums over the inverse training set and a subproblem, in parts (d is symmetric,
    // so a pair (training, sub) counts twice as (sub, training)): pairs within the inverse
    // training set (labels fixed), pairs of placeable shapes (recomputed only when their
    // labels differ from the last computed) and pairs of the subproblem's unplaceable shape u.
    const DiagonalSums fixed = diagonal_sums(d_, labels, inverse_training);
    std::vector<ShapeLabel> placeable_labels;
    DiagonalSums placeable_sums;
    auto subproblem_cost = [&](int u) {
      auto unchanged = [&](int q, const ShapeLabel& l) { return trial[static_cast<std::size_t>(q)] == l; };
      const bool same = !placeable_labels.empty() && std::equal(placeable.begin(), placeable.end(), placeable_labels.begin(), unchanged);
      if (!same) {
        placeable_labels.clear();
        placeable_sums = DiagonalSums{};
        for (int a : placeable) {
          placeable_labels.push_back(trial[static_cast<std::size_t>(a)]);
          const DiagonalSums to_training = contribution(d_, trial, inverse_training, a), within = contribution(d_, trial, placeable, a);
          placeable_sums.sum += 2 * to_training.sum + within.sum;
          placeable_sums.count += 2 * to_training.count + within.count;
        }
      }
      DiagonalSums sums{fixed.sum + placeable_sums.sum, fixed.count + placeable_sums.count};
      if (u >= 0) {
        const DiagonalSums to_training = contribution(d_, trial, inverse_training, u), within = contribution(d_, trial, placeable, u);
        sums.sum += 2 * (to_training.sum + within.sum);
        sums.count += 2 * (to_training.count + within.count);
      }
      return sums.value();
    };
    // The free placeable shapes alone: the subproblems whose u keeps its given label.
    TS_RETURN_IF_ERROR(solve(rows.size()));
    const std::vector<ShapeLabel> held = trial;
    double total = 0;
    int counted = 0;
    auto add = [&](double dc) {
      if (std::isnan(dc)) return;
      total += dc;
      ++counted;
    };
    if (unplaceable.empty()) add(subproblem_cost(-1));
    std::size_t next_free = free_placeable;
    for (int u : unplaceable) {
      if (!is_free(u)) {
        add(subproblem_cost(u));
        continue;
      }
      TS_RETURN_IF_ERROR(solve(next_free));
      add(subproblem_cost(u));
      for (std::size_t r = 0; r < free_placeable; ++r) trial[static_cast<std::size_t>(rows[r])] = held[static_cast<std::size_t>(rows[r])];
      trial[static_cast<std::size_t>(u)] = held[static_cast<std::size_t>(u)];
      ++next_free;
    }
    return counted > 0 ? total / counted : std::numeric_limits<double>::infinity();
  }

  /// True when no exchange of p's label with another query's lowers the diagonal cost.
  /// `own[a]` is contribution(d_, labels, all, a), `base` their sum, `table` of `labels`.
  bool swapping_minimum(int p, const std::vector<int>& queries, const std::vector<ShapeLabel>& labels, const ExchangeTable& table,
                        const std::vector<DiagonalSums>& own, const DiagonalSums& base) const {
    const double tolerance = 1e-12 * std::max(1.0, std::abs(base.sum));
    const auto sp = static_cast<std::size_t>(p);
    for (int q : queries) {
      const auto sq = static_cast<std::size_t>(q);
      if (q == p || !labels[sq].complete() || !compatible(known_[sp], labels[sq]) || !compatible(known_[sq], labels[sp])) continue;
      // Only pairs that involve p or q change; (p, q) itself is in both contributions, and
      // shares exactly one label before the exchange iff it does after.
      const double pair = shares_exactly_one(labels[sp], labels[sq]) ? 1.0 : 0.0;
      auto local = [&](const DiagonalSums& s, const DiagonalSums& t) {
        return DiagonalSums{2 * (s.sum + t.sum - pair * d_(p, q)), 2 * (s.count + t.count - pair)};
      };
      const DiagonalSums before = local(own[sp], own[sq]);
      const DiagonalSums after = local(table.exchanged(p, labels[sq], q, labels[sp]), table.exchanged(q, labels[sp], p, labels[sq]));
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
    WorkerPool workers(options_.threads);
    while (result.steps < options_.max_steps && !queries.empty()) {
      std::vector<ShapeLabel> heavy_function = result.labels, heavy_style = result.labels;
      TS_RETURN_IF_ERROR(assign(queries, lik, pool_left, 10 * options_.function_weight, options_.style_weight, heavy_function));
      TS_RETURN_IF_ERROR(assign(queries, lik, pool_left, options_.function_weight, 10 * options_.style_weight, heavy_style));
      int best = -1;
      double best_cost = std::numeric_limits<double>::infinity();
      std::vector<ShapeLabel> labels = result.labels;
      std::vector<DiagonalSums> own(static_cast<std::size_t>(n));
      DiagonalSums base;
      for (int a : all) {
        own[static_cast<std::size_t>(a)] = contribution(d_, labels, all, a);
        base.sum += own[static_cast<std::size_t>(a)].sum;
        base.count += own[static_cast<std::size_t>(a)].count;
      }
      const ExchangeTable table(d_, labels, styles_, functions_);
      // The queries' reliability tests and inverse problems are independent: run on the
      // worker threads, chosen in query order so that the result does not depend on the
      // thread count. An unreliable query's inverse cost stays NaN.
      std::vector<double> inverse_cost(queries.size(), std::numeric_limits<double>::quiet_NaN());
      TS_RETURN_IF_ERROR(workers.run(queries.size(), [&](std::size_t i) -> Status {
        const int p = queries[i];
        const auto sp = static_cast<std::size_t>(p);
        if (!labels[sp].complete() || heavy_function[sp] != labels[sp] || heavy_style[sp] != labels[sp]) return Status();
        if (!swapping_minimum(p, queries, labels, table, own, base)) return Status();
        TS_ASSIGN_OR_RETURN(inverse_cost[i], inverse_diagonal_cost(p, training, queries, labels));
        return Status();
      }));
      for (std::size_t i = 0; i < queries.size(); ++i) {
        // Inverse costs of different queries are often equal in exact arithmetic (same pairs,
        // same labels); a tie goes to the first query, whatever the rounding of the sums.
        const double idc = inverse_cost[i];
        if (std::isnan(idc)) continue;
        if (best < 0 ? idc < best_cost : idc < best_cost - 1e-12 * std::abs(best_cost)) best_cost = idc, best = queries[i];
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
  const Eigen::MatrixXd& function_d_;
  const Eigen::MatrixXd& style_d_;
  const Eigen::MatrixXd mean_d_;  ///< multi-step: (function + style) / 2 when they differ, else empty
  const Eigen::MatrixXd& d_;      ///< what the multi-step diagonal costs read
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
  return sort_shapes(distances, distances, labels, styles, functions, options);
}

Result<SortResult> sort_shapes(const Eigen::MatrixXd& function_distances, const Eigen::MatrixXd& style_distances,
                               std::span<const ShapeLabel> labels, int styles, int functions, const SortOptions& options) {
  const auto n = static_cast<Eigen::Index>(labels.size());
  if (styles < 1 || functions < 1) return Status(ErrorCode::kInvalidArgument, "sorting needs at least one style and one function");
  for (const Eigen::MatrixXd* d : {&function_distances, &style_distances}) {
    if (d->rows() != n || d->cols() != n) {
      return Status(ErrorCode::kInvalidArgument, "sorting: distances are " + std::to_string(d->rows()) + " × " +
                                                     std::to_string(d->cols()) + " for " + std::to_string(n) + " shapes");
    }
    if (!d->allFinite()) return Status(ErrorCode::kInvalidArgument, "sorting: non-finite distance");
  }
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
  return Sorter(function_distances, style_distances, labels, styles, functions, options).run();
}

}  // namespace turnstyle
