// The function and style metrics of label_metric.h: triples of labelled shapes, a logistic
// ranking fit of non-negative σ-normalized weights shrunk towards D_f's, and D_f's scale.
#include "turnstyle/decide/label_metric.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <set>
#include <string>
#include <vector>

#include "turnstyle/base/random.h"

namespace turnstyle {
namespace {

/// (anchor, positive, negative): the diagonal property holds when d(a, p) < d(a, q).
using Triple = std::array<int, 3>;

/// Shapes grouped by one label (`by_style`: by style, else by function).
std::vector<std::vector<int>> members(std::span<const ShapeLabel> labels, bool by_style) {
  int groups = 0;
  for (const ShapeLabel& l : labels) groups = std::max(groups, (by_style ? l.style : l.function) + 1);
  std::vector<std::vector<int>> out(static_cast<std::size_t>(groups));
  for (std::size_t i = 0; i < labels.size(); ++i) {
    out[static_cast<std::size_t>(by_style ? labels[i].style : labels[i].function)].push_back(static_cast<int>(i));
  }
  return out;
}

/// The triples of one side. Function side (`style_side` false): p shares a's function and not
/// its style, q has p's style and not a's function. Style side: the same with the labels
/// exchanged. Every triple when there are at most `max` of them, else `max` drawn by a seeded
/// walk (a, then p among its positives, then q among their negatives).
std::vector<Triple> side_triples(std::span<const ShapeLabel> labels, bool style_side, std::size_t max, std::uint64_t seed) {
  auto kept = [&](const ShapeLabel& l) { return style_side ? l.style : l.function; };     // shared by a and p
  auto varied = [&](const ShapeLabel& l) { return style_side ? l.function : l.style; };   // shared by p and q
  const std::vector<std::vector<int>> by_kept = members(labels, style_side), by_varied = members(labels, !style_side);
  const auto n = labels.size();
  // positives[a], and for each positive p the negatives: shapes of varied(p) whose kept label is not a's.
  std::vector<std::vector<int>> positives(n);
  std::size_t total = 0;
  for (std::size_t a = 0; a < n; ++a) {
    for (int p : by_kept[static_cast<std::size_t>(kept(labels[a]))]) {
      if (varied(labels[static_cast<std::size_t>(p)]) == varied(labels[a])) continue;
      std::size_t negatives = 0;
      for (int q : by_varied[static_cast<std::size_t>(varied(labels[static_cast<std::size_t>(p)]))]) {
        negatives += kept(labels[static_cast<std::size_t>(q)]) != kept(labels[a]);
      }
      if (negatives == 0) continue;
      positives[a].push_back(p);
      total += negatives;
    }
  }
  auto negatives_of = [&](std::size_t a, int p) {
    std::vector<int> out;
    for (int q : by_varied[static_cast<std::size_t>(varied(labels[static_cast<std::size_t>(p)]))]) {
      if (kept(labels[static_cast<std::size_t>(q)]) != kept(labels[a])) out.push_back(q);
    }
    return out;
  };
  std::vector<Triple> out;
  if (total <= max) {
    out.reserve(total);
    for (std::size_t a = 0; a < n; ++a) {
      for (int p : positives[a]) {
        for (int q : negatives_of(a, p)) out.push_back({static_cast<int>(a), p, q});
      }
    }
    return out;
  }
  std::vector<int> anchors;
  for (std::size_t a = 0; a < n; ++a) {
    if (!positives[a].empty()) anchors.push_back(static_cast<int>(a));
  }
  Rng rng(seed);
  out.reserve(max);
  while (out.size() < max) {
    const auto a = static_cast<std::size_t>(anchors[rng.below(anchors.size())]);
    const int p = positives[a][rng.below(positives[a].size())];
    const std::vector<int> negatives = negatives_of(a, p);
    out.push_back({static_cast<int>(a), p, negatives[rng.below(negatives.size())]});
  }
  return out;
}

/// Share of triples whose margin is positive (a zero margin counts ½).
double rate_of(const std::vector<double>& margin) {
  double good = 0;
  for (double m : margin) good += m > 0 ? 1.0 : (m == 0 ? 0.5 : 0.0);
  return margin.empty() ? 0.5 : good / static_cast<double>(margin.size());
}

/// Margins d(a, q) − d(a, p) of Σ_k weight_k d_k over the triples.
Result<std::vector<double>> margins(const PairMetrics& pair, const Eigen::VectorXd& weight, const std::vector<Triple>& triples) {
  std::vector<double> out(triples.size(), 0.0);
  for (std::size_t t = 0; t < triples.size(); ++t) {
    const auto [a, p, q] = triples[t];
    TS_ASSIGN_OR_RETURN(const Eigen::VectorXd dq, pair(a, q));
    TS_ASSIGN_OR_RETURN(const Eigen::VectorXd dp, pair(a, p));
    out[t] = weight.dot(dq - dp);
  }
  return out;
}

/// Median over the pairs i < j of Σ_k weight_k d_k(i, j) (every pair up to 2·10⁴, else a
/// seeded sample of that many).
Result<double> median_distance(const PairMetrics& pair, const Eigen::VectorXd& weight, Eigen::Index n, std::uint64_t seed) {
  constexpr std::size_t kPairs = 20000;
  std::vector<std::pair<int, int>> pairs;
  const auto all = static_cast<std::size_t>(n) * static_cast<std::size_t>(n - 1) / 2;
  if (all <= kPairs) {
    for (Eigen::Index i = 0; i < n; ++i) {
      for (Eigen::Index j = i + 1; j < n; ++j) pairs.emplace_back(static_cast<int>(i), static_cast<int>(j));
    }
  } else {
    Rng rng(seed);
    while (pairs.size() < kPairs) {
      const auto i = static_cast<int>(rng.below(static_cast<std::uint64_t>(n))), j = static_cast<int>(rng.below(static_cast<std::uint64_t>(n)));
      if (i != j) pairs.emplace_back(std::min(i, j), std::max(i, j));
    }
  }
  std::vector<double> d;
  d.reserve(pairs.size());
  for (const auto& [i, j] : pairs) {
    TS_ASSIGN_OR_RETURN(const Eigen::VectorXd v, pair(i, j));
    d.push_back(weight.dot(v));
  }
  if (d.empty()) return 0.0;
  const auto mid = d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2);
  std::nth_element(d.begin(), mid, d.end());
  return *mid;
}

/// Mean logistic loss log(1 + exp(−m_t)) of the margins m = X u over the triples, plus
/// λ‖u − u0‖², and its gradient (X: triples × metrics, σ-normalized margins).
double ranking_objective(const Eigen::MatrixXf& x, const Eigen::VectorXd& u, const Eigen::VectorXd& u0, double lambda, Eigen::VectorXd* gradient) {
  const Eigen::VectorXd m = (x * u.cast<float>()).cast<double>();  // in float, as X is held: no double copy of X
  double loss = 0;
  Eigen::VectorXd dm(m.size());
  for (Eigen::Index t = 0; t < m.size(); ++t) {
    // log(1 + e^{−m}) and its derivative −1 / (1 + e^{m}), computed without overflow.
    loss += m(t) > 0 ? std::log1p(std::exp(-m(t))) : -m(t) + std::log1p(std::exp(m(t)));
    dm(t) = m(t) > 0 ? -std::exp(-m(t)) / (1 + std::exp(-m(t))) : -1 / (1 + std::exp(m(t)));
  }
  const double count = static_cast<double>(std::max<Eigen::Index>(1, m.size()));
  if (gradient != nullptr) *gradient = (x.transpose() * dm.cast<float>()).cast<double>() / count + 2 * lambda * (u - u0);
  return loss / count + lambda * (u - u0).squaredNorm();
}

/// One side (see learn_label_metric): non-negative weights u in σ units minimizing the
/// logistic ranking loss of the triples' margins, shrunk towards the fallback's, by projected
/// gradient descent with a backtracking step.
Result<SideMetric> learn_side(const PairMetrics& pair, const std::vector<Triple>& triples, std::size_t references,
                              const ConsistencyWeights& fallback, const LabelMetricOptions& options) {
  SideMetric side;
  side.weight = fallback.weight;
  side.triples = triples.size();
  side.references = references;
  TS_ASSIGN_OR_RETURN(const std::vector<double> fallback_margins, margins(pair, fallback.weight, triples));
  side.fallback_rate = rate_of(fallback_margins);
  side.rate = side.fallback_rate;
  if (triples.size() < options.min_triples || side.references < options.min_references) return side;
  const auto k_count = fallback.weight.size();
  const auto t_count = static_cast<Eigen::Index>(triples.size());
  Eigen::MatrixXf x = Eigen::MatrixXf::Zero(t_count, k_count);
  Eigen::VectorXd u0 = Eigen::VectorXd::Zero(k_count);
  std::vector<bool> usable(static_cast<std::size_t>(k_count), false);
  for (Eigen::Index k = 0; k < k_count; ++k) {
    const double sigma = fallback.sigma(k);
    if (!(sigma > 0)) continue;
    usable[static_cast<std::size_t>(k)] = true;
    u0(k) = fallback.weight(k) * sigma;
  }
  for (Eigen::Index t = 0; t < t_count; ++t) {
    const auto [a, p, q] = triples[static_cast<std::size_t>(t)];
    TS_ASSIGN_OR_RETURN(const Eigen::VectorXd dq, pair(a, q));
    TS_ASSIGN_OR_RETURN(const Eigen::VectorXd dp, pair(a, p));
    for (Eigen::Index k = 0; k < k_count; ++k) {
      if (usable[static_cast<std::size_t>(k)]) x(t, k) = static_cast<float>((dq(k) - dp(k)) / fallback.sigma(k));
    }
  }
  auto project = [&](Eigen::VectorXd v) {
    for (Eigen::Index k = 0; k < k_count; ++k) v(k) = usable[static_cast<std::size_t>(k)] ? std::max(0.0, v(k)) : 0.0;
    return v;
  };
  Eigen::VectorXd u = u0, gradient;
  double value = ranking_objective(x, u, u0, options.shrinkage, &gradient);
  double step = 1.0;
  for (int iteration = 0; iteration < options.max_iterations; ++iteration) {
    Eigen::VectorXd next;
    double next_value = 0;
    for (;;) {  // backtracking: the projected step must lower the objective by the usual margin
      next = project(u - step * gradient);
      next_value = ranking_objective(x, next, u0, options.shrinkage, nullptr);
      if (next_value <= value - 0.5 / step * (next - u).squaredNorm() + 1e-15 || step < 1e-12) break;
      step *= 0.5;
    }
    const double change = (next - u).norm();
    u = next;
    value = ranking_objective(x, u, u0, options.shrinkage, &gradient);
    step *= 2;
    if (change <= 1e-7 * std::max(1.0, u.norm())) break;
  }
  Eigen::VectorXd weight = Eigen::VectorXd::Zero(k_count);
  for (Eigen::Index k = 0; k < k_count; ++k) {
    if (usable[static_cast<std::size_t>(k)]) weight(k) = u(k) / fallback.sigma(k);
  }
  if (!(weight.maxCoeff() > 0)) return side;
  side.weight = weight;
  side.learned = true;
  TS_ASSIGN_OR_RETURN(const std::vector<double> learned_margins, margins(pair, weight, triples));
  side.rate = rate_of(learned_margins);
  return side;
}

}  // namespace

Result<Eigen::MatrixXd> side_distances(std::span<const Eigen::MatrixXd> metrics, const SideMetric& side) {
  ConsistencyWeights weights;
  weights.weight = side.weight;
  return combine_metrics(metrics, weights);
}

LabelMetric fallback_label_metric(const ConsistencyWeights& fallback) {
  LabelMetric m;
  m.function.weight = m.style.weight = fallback.weight;
  return m;
}

namespace {

/// The distances of every metric between a and b, read from the n × n matrices.
PairMetrics matrix_pairs(std::span<const Eigen::MatrixXd> metrics) {
  return [metrics](int a, int b) -> Result<Eigen::VectorXd> {
    Eigen::VectorXd out(static_cast<Eigen::Index>(metrics.size()));
    for (std::size_t k = 0; k < metrics.size(); ++k) out(static_cast<Eigen::Index>(k)) = metrics[k](a, b);
    return out;
  };
}

}  // namespace

Result<LabelMetric> carry_label_metric(const LabelMetric& prior, const Eigen::VectorXd& prior_sigma, std::span<const Eigen::MatrixXd> metrics,
                                       const ConsistencyWeights& here) {
  const auto k = static_cast<Eigen::Index>(metrics.size());
  if (k == 0) return Status(ErrorCode::kInvalidArgument, "label metric: no metric");
  for (const Eigen::VectorXd* v : {&prior.function.weight, &prior.style.weight, &prior_sigma, &here.weight, &here.sigma}) {
    if (v->size() != k) {
      return Status(ErrorCode::kInvalidArgument, "carried label metric: " + std::to_string(v->size()) + " weights or scales for " +
                                                     std::to_string(k) + " metrics (learned with other descriptors?)");
    }
  }
  const Eigen::Index n = metrics[0].rows();
  for (const Eigen::MatrixXd& m : metrics) {
    if (m.rows() != n || m.cols() != n) return Status(ErrorCode::kInvalidArgument, "carried label metric: a metric is not one distance per pair");
    if (!m.allFinite()) return Status(ErrorCode::kInvalidArgument, "carried label metric: non-finite distance");
  }
  LabelMetric out = fallback_label_metric(here);
  if (!prior.learned()) return out;
  const PairMetrics pair = matrix_pairs(metrics);
  TS_ASSIGN_OR_RETURN(const double target, median_distance(pair, here.weight, n, 3));
  for (auto [from, to] : {std::pair{&prior.function, &out.function}, std::pair{&prior.style, &out.style}}) {
    if (!from->learned) continue;
    Eigen::VectorXd weight = Eigen::VectorXd::Zero(k);
    for (Eigen::Index m = 0; m < k; ++m) {
      if (prior_sigma(m) > 0 && here.sigma(m) > 0) weight(m) = from->weight(m) * prior_sigma(m) / here.sigma(m);
    }
    if (!(weight.maxCoeff() > 0)) continue;
    TS_ASSIGN_OR_RETURN(const double median, median_distance(pair, weight, n, 3));
    if (median > 0 && target > 0) weight *= target / median;
    to->weight = std::move(weight);
    to->learned = true;
    to->carried = true;
    to->triples = from->triples;
    to->references = from->references;
    to->rate = from->rate;
    to->fallback_rate = from->fallback_rate;
  }
  return out;
}

Result<LabelMetric> learn_label_metric(std::span<const Eigen::MatrixXd> metrics, std::span<const ShapeLabel> labels,
                                       const ConsistencyWeights& fallback, const LabelMetricOptions& options) {
  const auto n = static_cast<Eigen::Index>(labels.size());
  if (metrics.empty()) return Status(ErrorCode::kInvalidArgument, "label metric: no metric");
  for (const Eigen::MatrixXd& m : metrics) {
    if (m.rows() != n || m.cols() != n) return Status(ErrorCode::kInvalidArgument, "label metric: a metric is not one distance per pair of shapes");
    if (!m.allFinite()) return Status(ErrorCode::kInvalidArgument, "label metric: non-finite distance");
  }
  return learn_label_metric(matrix_pairs(metrics), metrics.size(), labels, fallback, options);
}

Result<LabelMetric> learn_label_metric(const PairMetrics& pair, std::size_t metrics, std::span<const ShapeLabel> labels,
                                       const ConsistencyWeights& fallback, const LabelMetricOptions& options) {
  const auto n = static_cast<Eigen::Index>(labels.size());
  const auto k = static_cast<Eigen::Index>(metrics);
  if (metrics == 0) return Status(ErrorCode::kInvalidArgument, "label metric: no metric");
  if (fallback.weight.size() != k || fallback.sigma.size() != k) {
    return Status(ErrorCode::kInvalidArgument, "label metric: " + std::to_string(fallback.weight.size()) + " fallback weights for " +
                                                   std::to_string(k) + " metrics");
  }
  for (const ShapeLabel& l : labels) {
    if (!l.complete()) return Status(ErrorCode::kInvalidArgument, "label metric: every shape needs its style and function");
  }
  const PairMetrics checked = [&](int a, int b) -> Result<Eigen::VectorXd> {
    TS_ASSIGN_OR_RETURN(Eigen::VectorXd v, pair(a, b));
    if (v.size() != k || !v.allFinite()) return Status(ErrorCode::kInvalidArgument, "label metric: a pair's distances are not one finite value per metric");
    return v;
  };
  // The reference groups of a side's triples: the styles (function side) or functions (style
  // side) their positives and negatives come from.
  auto references = [&](const std::vector<Triple>& triples, bool style_side) {
    std::set<int> groups;
    for (const Triple& t : triples) {
      const ShapeLabel& p = labels[static_cast<std::size_t>(t[1])];
      groups.insert(style_side ? p.function : p.style);
    }
    return groups.size();
  };
  LabelMetric out;
  const std::vector<Triple> function_triples = side_triples(labels, false, options.max_triples, options.seed);
  const std::vector<Triple> style_triples = side_triples(labels, true, options.max_triples, options.seed + 1);
  TS_ASSIGN_OR_RETURN(out.function, learn_side(checked, function_triples, references(function_triples, false), fallback, options));
  TS_ASSIGN_OR_RETURN(out.style, learn_side(checked, style_triples, references(style_triples, true), fallback, options));
  // One scale for every side: the median training distance of D_f.
  if (out.learned()) {
    TS_ASSIGN_OR_RETURN(const double target, median_distance(checked, fallback.weight, n, options.seed + 2));
    for (SideMetric* side : {&out.function, &out.style}) {
      if (!side->learned) continue;
      TS_ASSIGN_OR_RETURN(const double median, median_distance(checked, side->weight, n, options.seed + 2));
      if (median > 0 && target > 0) side->weight *= target / median;
    }
  }
  return out;
}

}  // namespace turnstyle
