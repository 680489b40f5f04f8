// Likelihoods (§7.2.1), the linear assignment solver, consistency learning (§7.3.1) and
// replacement ranking (§7.3.2). Sorting and the multi-step loop are in sort.cpp.
#include "turnstyle/decide/style.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <string>

namespace turnstyle {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
/// σ_k is the median training distance, but at least this fraction of the mean: histogram
/// distances reduced by the measurement error (§7.4.2) are often mostly zero, and a tiny median
/// would let a few outlying pairs dominate D_f.
constexpr double kMinSigmaOfMean = 0.25;

double median(std::vector<double> v) {
  if (v.empty()) return kNaN;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  if (v.size() % 2 == 1) return *mid;
  return 0.5 * (*mid + *std::max_element(v.begin(), mid));
}

Status check_labels(std::span<const ShapeLabel> labels, int styles, int functions) {
  for (const ShapeLabel& l : labels) {
    if (l.style < kUnknownLabel || l.style >= styles || l.function < kUnknownLabel || l.function >= functions) {
      return Status(ErrorCode::kInvalidArgument, "label (" + std::to_string(l.style) + ", " + std::to_string(l.function) +
                                                     ") outside " + std::to_string(styles) + " styles × " +
                                                     std::to_string(functions) + " functions");
    }
  }
  return Status();
}

/// The training shapes of one side of §7.2.1, ordered by the label held fixed (the group;
/// ascending index within each), with the label scored (the target) of each: built once per
/// training set, used for every query.
struct SideGrouping {
  int targets = 0;
  std::vector<int> offset;  ///< group g is entries [offset[g], offset[g + 1])
  std::vector<int> shape;   ///< training index
  std::vector<int> target;  ///< its target label
};

SideGrouping side_grouping(std::span<const ShapeLabel> training, int targets, int groups, bool target_is_style) {
  auto group_of = [&](const ShapeLabel& l) { return target_is_style ? l.function : l.style; };
  SideGrouping g;
  g.targets = targets;
  g.offset.assign(static_cast<std::size_t>(groups) + 1, 0);
  for (const ShapeLabel& l : training) {
    if (l.complete()) ++g.offset[static_cast<std::size_t>(group_of(l)) + 1];
  }
  std::partial_sum(g.offset.begin(), g.offset.end(), g.offset.begin());
  g.shape.resize(static_cast<std::size_t>(g.offset.back()));
  g.target.resize(g.shape.size());
  std::vector<int> fill(g.offset.begin(), g.offset.end() - 1);
  for (std::size_t t = 0; t < training.size(); ++t) {
    if (!training[t].complete()) continue;
    const auto at = static_cast<std::size_t>(fill[static_cast<std::size_t>(group_of(training[t]))]++);
    g.shape[at] = static_cast<int>(t);
    g.target[at] = target_is_style ? training[t].style : training[t].function;
  }
  return g;
}

/// Per-target running values of side_likelihoods, kept between queries (own* are reset to
/// their initial values after each group, for the targets it touched).
struct SideScratch {
  std::vector<double> own, own_sum, group_sum, group_max;
  std::vector<int> own_count, group_count;
  std::vector<std::size_t> touched;
};

/// One side of §7.2.1: the likelihood of each target label of `grouping` for a query at
/// distances `d` to the training shapes, in O(training + targets). Within a group, the
/// partials d(t) − own_j over its shapes of other targets are summed as
/// (Σ d − Σ_j d) − n · own_j, and their minimum is the smallest own_k of another target.
void side_likelihoods(const Eigen::Ref<const Eigen::VectorXd>& d, const SideGrouping& grouping, SideScratch& scratch, Eigen::VectorXd& out,
                      std::vector<bool>& determined) {
  const auto targets = static_cast<std::size_t>(grouping.targets);
  const std::size_t groups = grouping.offset.size() - 1;
  const double inf = std::numeric_limits<double>::infinity();
  SideScratch& w = scratch;
  out = Eigen::VectorXd::Zero(grouping.targets);
  determined.assign(targets, false);
  w.group_sum.assign(targets, 0.0);
  w.group_max.assign(targets, -inf);
  w.group_count.assign(targets, 0);
  w.own.assign(targets, inf);
  w.own_sum.assign(targets, 0.0);
  w.own_count.assign(targets, 0);
  for (std::size_t g = 0; g < groups; ++g) {
    const auto first = static_cast<std::size_t>(grouping.offset[g]), last = static_cast<std::size_t>(grouping.offset[g + 1]);
    // own_j: the distance to the group's shape of target j (the nearest when several).
    w.touched.clear();
    double total = 0;
    for (std::size_t e = first; e < last; ++e) {
      const auto j = static_cast<std::size_t>(grouping.target[e]);
      const double de = d(grouping.shape[e]);
      if (w.own_count[j]++ == 0) w.touched.push_back(j);
      w.own[j] = std::min(w.own[j], de);
      w.own_sum[j] += de;
      total += de;
    }
    // The two smallest own_k of distinct targets: the minimum over other targets' shapes.
    std::size_t nearest = targets;
    double first_min = inf, second_min = inf;
    for (std::size_t k : w.touched) {
      if (w.own[k] < first_min) {
        second_min = first_min, first_min = w.own[k], nearest = k;
      } else if (w.own[k] < second_min) {
        second_min = w.own[k];
      }
    }
    const auto entries = static_cast<int>(last - first);
    for (std::size_t j : w.touched) {
      const int others = entries - w.own_count[j];
      if (others > 0) {
        const double partial_min = (j == nearest ? second_min : first_min) - w.own[j];
        const double value = ((total - w.own_sum[j]) - others * w.own[j]) / static_cast<double>(others) + partial_min;
        w.group_sum[j] += value;
        w.group_max[j] = std::max(w.group_max[j], value);
        ++w.group_count[j];
      }
      w.own[j] = inf, w.own_sum[j] = 0, w.own_count[j] = 0;
    }
  }
  // Across groups: mean + max.
  for (std::size_t j = 0; j < targets; ++j) {
    if (w.group_count[j] == 0) continue;
    out(static_cast<Eigen::Index>(j)) = w.group_sum[j] / static_cast<double>(w.group_count[j]) + w.group_max[j];
    determined[j] = true;
  }
}

/// The fallback of label_likelihoods for a side §7.2.1 leaves undetermined: −(distance to the
/// nearest training shape carrying the label).
void nearest_neighbour_scores(const Eigen::Ref<const Eigen::VectorXd>& d, std::span<const ShapeLabel> training, int targets,
                              bool target_is_style, Eigen::VectorXd& out, std::vector<bool>& determined) {
  Eigen::VectorXd nearest = Eigen::VectorXd::Constant(targets, std::numeric_limits<double>::infinity());
  for (std::size_t t = 0; t < training.size(); ++t) {
    const int j = target_is_style ? training[t].style : training[t].function;
    if (j >= 0) nearest(j) = std::min(nearest(j), d(static_cast<Eigen::Index>(t)));
  }
  for (int j = 0; j < targets; ++j) {
    const bool carried = std::isfinite(nearest(j));
    out(j) = carried ? -nearest(j) : 0.0;
    determined[static_cast<std::size_t>(j)] = carried;
  }
}

bool none(const std::vector<bool>& flags) { return std::find(flags.begin(), flags.end(), true) == flags.end(); }

/// Likelihoods of one query (both sides, with the fallback): the style side from its style
/// distances, the function side from its function distances (the same vector when one
/// metric serves both).
Likelihoods query_likelihoods(const Eigen::Ref<const Eigen::VectorXd>& function_distances, const Eigen::Ref<const Eigen::VectorXd>& style_distances,
                              std::span<const ShapeLabel> training, const SideGrouping& styles, const SideGrouping& functions,
                              SideScratch& scratch) {
  Likelihoods l;
  side_likelihoods(style_distances, styles, scratch, l.style, l.style_determined);
  side_likelihoods(function_distances, functions, scratch, l.function, l.function_determined);
  if (none(l.style_determined)) {
    nearest_neighbour_scores(style_distances, training, styles.targets, true, l.style, l.style_determined);
    l.style_by_neighbour = !none(l.style_determined);
  }
  if (none(l.function_determined)) {
    nearest_neighbour_scores(function_distances, training, functions.targets, false, l.function, l.function_determined);
    l.function_by_neighbour = !none(l.function_determined);
  }
  return l;
}

Status check_likelihood_input(Eigen::Index distances, bool finite, std::span<const ShapeLabel> training, int styles, int functions) {
  if (styles < 1 || functions < 1) return Status(ErrorCode::kInvalidArgument, "likelihoods need at least one style and one function");
  if (static_cast<std::size_t>(distances) != training.size()) {
    return Status(ErrorCode::kInvalidArgument,
                  "likelihoods: " + std::to_string(distances) + " distances for " + std::to_string(training.size()) + " training shapes");
  }
  if (!finite) return Status(ErrorCode::kInvalidArgument, "likelihoods: non-finite distance");
  return check_labels(training, styles, functions);
}

}  // namespace

Result<Likelihoods> label_likelihoods(const Eigen::Ref<const Eigen::VectorXd>& distances, std::span<const ShapeLabel> training,
                                      int styles, int functions) {
  return label_likelihoods(distances, distances, training, styles, functions);
}

Result<Likelihoods> label_likelihoods(const Eigen::Ref<const Eigen::VectorXd>& function_distances,
                                      const Eigen::Ref<const Eigen::VectorXd>& style_distances, std::span<const ShapeLabel> training,
                                      int styles, int functions) {
  if (function_distances.size() != style_distances.size()) {
    return Status(ErrorCode::kInvalidArgument, "likelihoods: " + std::to_string(function_distances.size()) + " function distances but " +
                                                   std::to_string(style_distances.size()) + " style distances");
  }
  TS_RETURN_IF_ERROR(check_likelihood_input(function_distances.size(), function_distances.allFinite() && style_distances.allFinite(),
                                            training, styles, functions));
  SideScratch scratch;
  return query_likelihoods(function_distances, style_distances, training, side_grouping(training, styles, functions, true),
                           side_grouping(training, functions, styles, false), scratch);
}

Result<std::vector<Likelihoods>> label_likelihoods_per_row(const Eigen::Ref<const Eigen::MatrixXd>& distances,
                                                           std::span<const ShapeLabel> training, int styles, int functions) {
  return label_likelihoods_per_row(distances, distances, training, styles, functions);
}

Result<std::vector<Likelihoods>> label_likelihoods_per_row(const Eigen::Ref<const Eigen::MatrixXd>& function_distances,
                                                           const Eigen::Ref<const Eigen::MatrixXd>& style_distances,
                                                           std::span<const ShapeLabel> training, int styles, int functions) {
  if (function_distances.rows() != style_distances.rows() || function_distances.cols() != style_distances.cols()) {
    return Status(ErrorCode::kInvalidArgument, "likelihoods: the function and style distances differ in shape");
  }
  TS_RETURN_IF_ERROR(check_likelihood_input(function_distances.cols(), function_distances.allFinite() && style_distances.allFinite(),
                                            training, styles, functions));
  const SideGrouping style_side = side_grouping(training, styles, functions, true);
  const SideGrouping function_side = side_grouping(training, functions, styles, false);
  std::vector<Likelihoods> out;
  out.reserve(static_cast<std::size_t>(function_distances.rows()));
  Eigen::VectorXd function_row(function_distances.cols()), style_row(style_distances.cols());
  SideScratch scratch;
  for (Eigen::Index r = 0; r < function_distances.rows(); ++r) {
    if (function_distances.cols() > 0) {  // (no row block of an empty matrix's null data)
      function_row = function_distances.row(r).transpose();
      style_row = style_distances.row(r).transpose();
    }
    out.push_back(query_likelihoods(function_row, style_row, training, style_side, function_side, scratch));
  }
  return out;
}

Result<Assignment> solve_assignment(const Eigen::MatrixXd& cost) {
  if (!cost.allFinite()) return Status(ErrorCode::kInvalidArgument, "assignment: non-finite cost");
  Assignment result;
  result.column_of_row.assign(static_cast<std::size_t>(cost.rows()), -1);
  if (cost.rows() == 0 || cost.cols() == 0) return result;
  if (cost.rows() > cost.cols()) {
    TS_ASSIGN_OR_RETURN(Assignment transposed, solve_assignment(cost.transpose()));
    for (std::size_t c = 0; c < transposed.column_of_row.size(); ++c) {
      if (transposed.column_of_row[c] >= 0) result.column_of_row[static_cast<std::size_t>(transposed.column_of_row[c])] = static_cast<int>(c);
    }
    result.cost = transposed.cost;
    return result;
  }
  // Rows are added one at a time; each addition grows a shortest-path tree over the columns
  // in reduced costs c(i, j) − u(i) − v(j) ≥ 0 until it reaches a free column, then flips
  // the path. Index 0 of the column arrays is a virtual column that holds the new row.
  const int n = static_cast<int>(cost.rows()), m = static_cast<int>(cost.cols());
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> u(static_cast<std::size_t>(n) + 1, 0.0), v(static_cast<std::size_t>(m) + 1, 0.0), slack;
  std::vector<int> row_of_col(static_cast<std::size_t>(m) + 1, 0), previous(static_cast<std::size_t>(m) + 1, 0);
  std::vector<char> in_tree;
  for (int row = 1; row <= n; ++row) {
    row_of_col[0] = row;
    int col = 0;
    slack.assign(static_cast<std::size_t>(m) + 1, inf);
    in_tree.assign(static_cast<std::size_t>(m) + 1, 0);
    do {
      in_tree[static_cast<std::size_t>(col)] = 1;
      const int i = row_of_col[static_cast<std::size_t>(col)];
      double delta = inf;
      int next = -1;
      for (int j = 1; j <= m; ++j) {
        if (in_tree[static_cast<std::size_t>(j)]) continue;
        const double reduced = cost(i - 1, j - 1) - u[static_cast<std::size_t>(i)] - v[static_cast<std::size_t>(j)];
        if (reduced < slack[static_cast<std::size_t>(j)]) {
          slack[static_cast<std::size_t>(j)] = reduced;
          previous[static_cast<std::size_t>(j)] = col;
        }
        if (slack[static_cast<std::size_t>(j)] < delta) {
          delta = slack[static_cast<std::size_t>(j)];
          next = j;
        }
      }
      if (next < 0) return Status(ErrorCode::kInternal, "assignment: no augmenting path");
      for (int j = 0; j <= m; ++j) {
        if (in_tree[static_cast<std::size_t>(j)]) {
          u[static_cast<std::size_t>(row_of_col[static_cast<std::size_t>(j)])] += delta;
          v[static_cast<std::size_t>(j)] -= delta;
        } else {
          slack[static_cast<std::size_t>(j)] -= delta;
        }
      }
      col = next;
    } while (row_of_col[static_cast<std::size_t>(col)] != 0);
    while (col != 0) {
      const int back = previous[static_cast<std::size_t>(col)];
      row_of_col[static_cast<std::size_t>(col)] = row_of_col[static_cast<std::size_t>(back)];
      col = back;
    }
  }
  for (int j = 1; j <= m; ++j) {
    const int i = row_of_col[static_cast<std::size_t>(j)];
    if (i > 0) {
      result.column_of_row[static_cast<std::size_t>(i - 1)] = j - 1;
      result.cost += cost(i - 1, j - 1);
    }
  }
  return result;
}

Eigen::MatrixXd function_consistency(const Eigen::MatrixXd& distances, std::span<const ShapeLabel> labels, int functions) {
  Eigen::MatrixXd cs = Eigen::MatrixXd::Constant(functions, functions, kNaN);
  if (functions < 1) return cs;
  cs.diagonal().setZero();
  int styles = 0;
  for (const ShapeLabel& l : labels) styles = std::max(styles, l.style + 1);
  // shape_of(f, s): the first shape carrying (s, f), −1 if none.
  std::vector<int> shape_of(static_cast<std::size_t>(functions) * static_cast<std::size_t>(std::max(styles, 1)), -1);
  for (std::size_t t = 0; t < labels.size(); ++t) {
    const ShapeLabel& l = labels[t];
    if (!l.complete() || l.function >= functions) continue;
    int& slot = shape_of[static_cast<std::size_t>(l.function) * static_cast<std::size_t>(styles) + static_cast<std::size_t>(l.style)];
    if (slot < 0) slot = static_cast<int>(t);
  }
  auto at = [&](int f, int s) { return shape_of[static_cast<std::size_t>(f) * static_cast<std::size_t>(styles) + static_cast<std::size_t>(s)]; };
  std::vector<double> a, b;
  for (int f1 = 0; f1 < functions; ++f1) {
    for (int f2 = f1 + 1; f2 < functions; ++f2) {
      a.clear();
      b.clear();
      for (int s1 = 0; s1 < styles; ++s1) {
        for (int s2 = s1 + 1; s2 < styles; ++s2) {
          if (at(f1, s1) < 0 || at(f1, s2) < 0 || at(f2, s1) < 0 || at(f2, s2) < 0) continue;
          a.push_back(distances(at(f1, s1), at(f1, s2)));
          b.push_back(distances(at(f2, s1), at(f2, s2)));
        }
      }
      if (a.size() < 2) continue;
      const double ma = median(a), mb = median(b);
      if (!(ma > 0) || !(mb > 0)) continue;
      double sum = 0;
      for (std::size_t k = 0; k < a.size(); ++k) sum += std::pow(a[k] / ma - b[k] / mb, 2);
      cs(f1, f2) = cs(f2, f1) = std::sqrt(sum);
    }
  }
  return cs;
}

double total_consistency(const Eigen::MatrixXd& consistency) {
  double sum = 0;
  bool any = false;
  for (Eigen::Index i = 0; i < consistency.rows(); ++i) {
    for (Eigen::Index j = i + 1; j < consistency.cols(); ++j) {
      if (std::isnan(consistency(i, j))) continue;
      sum += consistency(i, j);
      any = true;
    }
  }
  return any ? sum : kNaN;
}

int most_likely(const Eigen::VectorXd& likelihood, const std::vector<bool>& determined) {
  int arg = kUnknownLabel;
  for (Eigen::Index i = 0; i < likelihood.size(); ++i) {
    if (determined[static_cast<std::size_t>(i)] && (arg < 0 || likelihood(i) > likelihood(arg))) arg = static_cast<int>(i);
  }
  return arg;
}

double metric_scale(std::vector<double> distances) {
  if (distances.empty()) return 0.0;
  const double mean = std::accumulate(distances.begin(), distances.end(), 0.0) / static_cast<double>(distances.size());
  return std::max(median(std::move(distances)), kMinSigmaOfMean * mean);
}

Result<ConsistencyWeights> weights_from_consistency(const Eigen::VectorXd& tcf, const Eigen::VectorXd& sigma, std::span<const int> families) {
  if (tcf.size() == 0 || tcf.size() != sigma.size()) {
    return Status(ErrorCode::kInvalidArgument, "consistency weights: one TCF and one σ per metric expected");
  }
  if (!families.empty() && static_cast<Eigen::Index>(families.size()) != tcf.size()) {
    return Status(ErrorCode::kInvalidArgument, "consistency weights: one family per metric expected");
  }
  // Without consistency a metric's share of D_f is 1 / (its family's size).
  auto family_size = [&](Eigen::Index m) {
    if (families.empty()) return 1.0;
    int members = 0;  // those that can tell shapes apart
    for (Eigen::Index j = 0; j < sigma.size(); ++j) members += families[static_cast<std::size_t>(j)] == families[static_cast<std::size_t>(m)] && sigma(j) > 0;
    return static_cast<double>(members);
  };
  if (!(sigma.array() > 0).any()) {
    return Status(ErrorCode::kDegenerateInput, "consistency weights: every metric has a zero median distance");
  }
  ConsistencyWeights w;
  w.tcf = tcf;
  w.sigma = sigma;
  w.weight.resize(tcf.size());
  double tcf_sum = 0;
  int defined = 0;
  for (Eigen::Index m = 0; m < tcf.size(); ++m) {
    if (!std::isnan(w.tcf(m))) tcf_sum += w.tcf(m), ++defined;
  }
  w.consistency_defined = defined > 0;
  const double mean_tcf = defined > 0 ? tcf_sum / defined : kNaN;
  for (Eigen::Index m = 0; m < tcf.size(); ++m) {
    if (!(w.sigma(m) > 0)) {
      w.weight(m) = 0.0;  // a metric that cannot tell the training shapes apart
    } else if (!w.consistency_defined) {
      w.weight(m) = std::exp(-2.0) / (w.sigma(m) * family_size(m));
    } else if (std::isnan(w.tcf(m))) {
      w.weight(m) = 0.0;  // its consistency cannot be judged while the others' can
    } else {
      w.weight(m) = std::exp(-2.0 * (mean_tcf > 0 ? w.tcf(m) / mean_tcf : 1.0)) / w.sigma(m);
    }
  }
  return w;
}

Result<ConsistencyWeights> consistency_weights(std::span<const Eigen::MatrixXd> metrics, std::span<const ShapeLabel> labels,
                                               int functions, std::span<const int> families) {
  if (metrics.empty()) return Status(ErrorCode::kInvalidArgument, "consistency weights need at least one metric");
  const auto n = static_cast<Eigen::Index>(labels.size());
  const auto k = static_cast<Eigen::Index>(metrics.size());
  Eigen::VectorXd tcf(k), sigma(k);
  for (Eigen::Index m = 0; m < k; ++m) {
    const Eigen::MatrixXd& d = metrics[static_cast<std::size_t>(m)];
    if (d.rows() != n || d.cols() != n) return Status(ErrorCode::kInvalidArgument, "consistency weights: metric " + std::to_string(m) + " is not labels × labels");
    if (!d.allFinite()) return Status(ErrorCode::kInvalidArgument, "consistency weights: metric " + std::to_string(m) + " has a non-finite entry");
    std::vector<double> upper;
    for (Eigen::Index i = 0; i < n; ++i) {
      for (Eigen::Index j = i + 1; j < n; ++j) upper.push_back(d(i, j));
    }
    sigma(m) = metric_scale(std::move(upper));
    tcf(m) = sigma(m) > 0 ? total_consistency(function_consistency(d, labels, functions)) : kNaN;
  }
  return weights_from_consistency(tcf, sigma, families);
}

Result<Eigen::MatrixXd> combine_metrics(std::span<const Eigen::MatrixXd> metrics, const ConsistencyWeights& weights) {
  if (metrics.empty() || static_cast<Eigen::Index>(metrics.size()) != weights.weight.size()) {
    return Status(ErrorCode::kInvalidArgument, "combine_metrics: " + std::to_string(metrics.size()) + " metrics for " +
                                                   std::to_string(weights.weight.size()) + " weights");
  }
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(metrics[0].rows(), metrics[0].cols());
  for (std::size_t m = 0; m < metrics.size(); ++m) {
    if (metrics[m].rows() != out.rows() || metrics[m].cols() != out.cols()) {
      return Status(ErrorCode::kInvalidArgument, "combine_metrics: metric " + std::to_string(m) + " has another shape");
    }
    out += weights.weight(static_cast<Eigen::Index>(m)) * metrics[m];
  }
  return out;
}

const char* strategy_name(ReplacementStrategy strategy) {
  switch (strategy) {
    case ReplacementStrategy::kAverage: return "average";
    case ReplacementStrategy::kWeighted: return "weighted";
    case ReplacementStrategy::kBest: return "best";
  }
  return "?";
}

Result<ReplacementStrategy> parse_strategy(const char* name) {
  for (ReplacementStrategy s : {ReplacementStrategy::kAverage, ReplacementStrategy::kWeighted, ReplacementStrategy::kBest}) {
    if (name != nullptr && std::strcmp(name, strategy_name(s)) == 0) return s;
  }
  return Status(ErrorCode::kInvalidArgument, std::string("unknown strategy '") + (name ? name : "") + "' (average, weighted, best)");
}

namespace {

/// library index of (style, function), −1 if the library has none; first occurrence wins.
std::vector<int> library_table(std::span<const ShapeLabel> library, int styles, int functions) {
  std::vector<int> table(static_cast<std::size_t>(styles) * static_cast<std::size_t>(functions), -1);
  for (std::size_t t = 0; t < library.size(); ++t) {
    if (!library[t].complete()) continue;
    int& slot = table[static_cast<std::size_t>(library[t].style) * static_cast<std::size_t>(functions) + static_cast<std::size_t>(library[t].function)];
    if (slot < 0) slot = static_cast<int>(t);
  }
  return table;
}

void sort_candidates(std::vector<ReplacementCandidate>& c) {
  std::stable_sort(c.begin(), c.end(), [](const ReplacementCandidate& a, const ReplacementCandidate& b) { return a.score < b.score; });
}

}  // namespace

Result<std::vector<ReplacementCandidate>> rank_replacements(const Eigen::MatrixXd& patient_to_library,
                                                            std::span<const int> patient_functions,
                                                            std::span<const ShapeLabel> library_labels,
                                                            const Eigen::MatrixXd& library_consistency, int missing_function,
                                                            ReplacementStrategy strategy) {
  const int functions = static_cast<int>(library_consistency.rows());
  if (library_consistency.cols() != functions || missing_function < 0 || missing_function >= functions) {
    return Status(ErrorCode::kInvalidArgument, "replacement: missing function " + std::to_string(missing_function) + " outside " +
                                                   std::to_string(functions) + " functions");
  }
  if (patient_to_library.rows() != static_cast<Eigen::Index>(patient_functions.size()) ||
      patient_to_library.cols() != static_cast<Eigen::Index>(library_labels.size())) {
    return Status(ErrorCode::kInvalidArgument, "replacement: distance matrix is not patient × library");
  }
  if (patient_functions.empty()) return Status(ErrorCode::kInvalidArgument, "replacement: the patient has no shapes");
  if (!patient_to_library.allFinite()) return Status(ErrorCode::kInvalidArgument, "replacement: non-finite distance");
  int styles = 0;
  for (const ShapeLabel& l : library_labels) styles = std::max(styles, l.style + 1);
  TS_RETURN_IF_ERROR(check_labels(library_labels, styles, functions));
  for (int f : patient_functions) {
    if (f < 0 || f >= functions) return Status(ErrorCode::kInvalidArgument, "replacement: patient function " + std::to_string(f) + " unknown");
    if (f == missing_function) return Status(ErrorCode::kInvalidArgument, "replacement: the patient already has the missing function");
  }
  // Weight of each patient shape: exp(−2 cs / mean cs) over the patient's functions with a
  // defined cs to the missing one; the best strategy keeps only the smallest cs.
  std::vector<double> weight(patient_functions.size(), 1.0);
  if (strategy != ReplacementStrategy::kAverage) {
    double mean_cs = 0;
    int defined = 0;
    for (int f : patient_functions) {
      const double cs = library_consistency(missing_function, f);
      if (!std::isnan(cs)) mean_cs += cs, ++defined;
    }
    if (defined == 0) {
      return Status(ErrorCode::kInvalidArgument, std::string("replacement: no consistency is known between the missing function and the patient's (use --strategy average)"));
    }
    mean_cs /= defined;
    std::size_t best = 0;
    for (std::size_t q = 0; q < patient_functions.size(); ++q) {
      const double cs = library_consistency(missing_function, patient_functions[q]);
      weight[q] = std::isnan(cs) ? 0.0 : (mean_cs > 0 ? std::exp(-2.0 * cs / mean_cs) : 1.0);
      if (weight[q] > weight[best]) best = q;
    }
    if (strategy == ReplacementStrategy::kBest) {
      for (std::size_t q = 0; q < weight.size(); ++q) weight[q] = q == best ? 1.0 : 0.0;
    }
  }
  const std::vector<int> table = library_table(library_labels, styles, functions);
  std::vector<ReplacementCandidate> candidates;
  for (int s = 0; s < styles; ++s) {
    const int donor = table[static_cast<std::size_t>(s) * static_cast<std::size_t>(functions) + static_cast<std::size_t>(missing_function)];
    if (donor < 0) continue;
    double sum = 0, total_weight = 0;
    for (std::size_t q = 0; q < patient_functions.size(); ++q) {
      const int shape = table[static_cast<std::size_t>(s) * static_cast<std::size_t>(functions) + static_cast<std::size_t>(patient_functions[q])];
      if (shape < 0 || weight[q] == 0) continue;
      sum += weight[q] * patient_to_library(static_cast<Eigen::Index>(q), shape);
      total_weight += weight[q];
    }
    if (total_weight == 0) continue;  // this style shares no weighted function with the patient
    candidates.push_back({s, donor, sum / total_weight});
  }
  sort_candidates(candidates);
  return candidates;
}

Result<std::vector<ReplacementCandidate>> true_replacement_ranking(const Eigen::Ref<const Eigen::VectorXd>& missing_to_library,
                                                                   std::span<const ShapeLabel> library_labels,
                                                                   int missing_function) {
  if (missing_to_library.size() != static_cast<Eigen::Index>(library_labels.size())) {
    return Status(ErrorCode::kInvalidArgument, "true ranking: one distance per library shape expected");
  }
  if (!missing_to_library.allFinite()) return Status(ErrorCode::kInvalidArgument, "true ranking: non-finite distance");
  std::vector<ReplacementCandidate> candidates;
  std::vector<bool> seen;
  for (std::size_t t = 0; t < library_labels.size(); ++t) {
    const ShapeLabel& l = library_labels[t];
    if (!l.complete() || l.function != missing_function) continue;
    if (seen.size() <= static_cast<std::size_t>(l.style)) seen.resize(static_cast<std::size_t>(l.style) + 1, false);
    if (seen[static_cast<std::size_t>(l.style)]) continue;
    seen[static_cast<std::size_t>(l.style)] = true;
    candidates.push_back({l.style, static_cast<int>(t), missing_to_library(static_cast<Eigen::Index>(t))});
  }
  sort_candidates(candidates);
  return candidates;
}

}  // namespace turnstyle
