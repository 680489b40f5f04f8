// A function metric and a style metric learned from labelled shapes (issue 37, beyond the
// thesis): where D_f of eq. 7.5 weighs each metric by how consistently it orders the functions
// (§7.3.1), these weigh each metric by how often it gives the diagonal property (§7.2.1) that
// the likelihoods of each side rely on, measured on triples of labelled shapes. The function
// side of the likelihoods then reads the function metric and the style side the style metric
// (style.h's two-distance label_likelihoods and sort_shapes).
#pragma once
#include <cstdint>
#include <functional>
#include <span>
#include <Eigen/Core>
#include "turnstyle/base/status.h"
#include "turnstyle/decide/style.h"

namespace turnstyle {

/// One side's learned combination D_side = Σ_k weight_k · d_k. `learned` false: the labels
/// gave too few triples for that side, and `weight` is the fallback's (eq. 7.5).
struct SideMetric {
  bool learned = false;
  Eigen::VectorXd weight;
  double rate = 0.0;      ///< diagonal-property rate of D_side on its training triples (0.5 = chance)
  double fallback_rate = 0.0;  ///< the same rate of the fallback D_f
  std::size_t triples = 0;     ///< training triples of that side
  /// The styles (function side) or functions (style side) the triples' positives and negatives
  /// come from: with one, every triple compares against the same set, and nothing is learned.
  std::size_t references = 0;
  /// Learned on another corpus and carried to these shapes (carry_label_metric): `triples`,
  /// `references` and the rates are the corpus's.
  bool carried = false;
};

struct LabelMetric {
  SideMetric function, style;
  bool learned() const { return function.learned || style.learned; }
};

struct LabelMetricOptions {
  /// At most this many triples per side (a seeded sample when the labels give more): the fit
  /// holds one float per triple and metric (50000 × 57 metrics: 11 MB).
  std::size_t max_triples = 50000;
  /// Fewer triples than this for a side: that side is not learned.
  std::size_t min_triples = 20;
  /// Fewer reference groups than this (SideMetric::references): that side is not learned.
  /// One set plus one function known (the chess protocol's runs) gives each side one: its
  /// weights would learn that set's quirks (on the nine real sets they raised the per-run
  /// mismatches from 9.7 to 11.7, docs/results.md).
  std::size_t min_references = 2;
  /// λ of the pull towards the fallback's weights (in σ units): the larger, the less the
  /// triples move them.
  double shrinkage = 0.1;
  int max_iterations = 500;  ///< projected-gradient iterations
  std::uint64_t seed = 1;
};

/// Learns both sides from the labelled shapes (`labels` complete; metrics n × n each, in the
/// model's metric order). A function triple (a, p, q): p shares a's function and not its
/// style, q has p's style and not a's function; the diagonal property holds when
/// D(a, p) < D(a, q) (a tie counts ½). A style triple exchanges style and function. Each side's
/// weights u_k (in units of 1/σ_k, σ from `fallback`) are non-negative and minimize the mean
/// logistic loss log(1 + exp(−(D(a, q) − D(a, p)))) over its triples plus
/// shrinkage · ‖u − u_f‖², u_f the fallback's (eq. 7.5) weights: with few triples D_side stays
/// near D_f. Each is then scaled so that the median training distance is D_f's, which keeps
/// costs on one scale whichever side was learned. Error when the inputs disagree in size or a
/// label is incomplete.
Result<LabelMetric> learn_label_metric(std::span<const Eigen::MatrixXd> metrics, std::span<const ShapeLabel> labels,
                                       const ConsistencyWeights& fallback, const LabelMetricOptions& options = {});

/// Every metric's distance between shapes a and b (one value per metric): how the learning
/// reads distances when they are not all held as matrices (a library's sample).
using PairMetrics = std::function<Result<Eigen::VectorXd>(int a, int b)>;
/// learn_label_metric from distances read pair by pair (`metrics` per pair); the one above
/// reads its matrices this way.
Result<LabelMetric> learn_label_metric(const PairMetrics& pair, std::size_t metrics, std::span<const ShapeLabel> labels,
                                       const ConsistencyWeights& fallback, const LabelMetricOptions& options = {});

/// D_side = Σ_k weight_k · d_k of one side for matrices of one shape (as combine_metrics).
Result<Eigen::MatrixXd> side_distances(std::span<const Eigen::MatrixXd> metrics, const SideMetric& side);

/// The label metric that learned nothing: both sides are `fallback`'s D_f.
LabelMetric fallback_label_metric(const ConsistencyWeights& fallback);

/// A label metric learned on other shapes (a labelled corpus of earlier sets or patients,
/// `prior` with that corpus's σ_k in `prior_sigma`) carried to these shapes, whose metrics
/// (n × n each) and D_f are `metrics` and `here`: each side the corpus learned keeps its
/// weights in σ units, u_k = weight_k · σ_k(corpus), and reads u_k / σ_k(here), scaled so
/// that its median distance over these shapes is D_f's (as learn_label_metric scales); a side
/// the corpus did not learn, or a metric without a scale on either side, is D_f's. No label
/// of these shapes is read. Error when the sizes disagree.
Result<LabelMetric> carry_label_metric(const LabelMetric& prior, const Eigen::VectorXd& prior_sigma, std::span<const Eigen::MatrixXd> metrics,
                                       const ConsistencyWeights& here);

}  // namespace turnstyle
