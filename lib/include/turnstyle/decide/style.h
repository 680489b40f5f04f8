// Style and function from dissimilarities (thesis chapter 7): the likelihoods of §7.2.1, the
// assignment of a batch under the uniqueness constraint (§7.2.2), multi-step assignment
// (§7.2.2.1), consistency learning and the combined metric D_f (§7.3.1), and replacement
// queries (§7.3.2, §7.5.3). Everything here works on dissimilarity matrices, whatever the
// descriptor that produced them. Styles and functions are integer ids 0..count−1.
#pragma once
#include <span>
#include <vector>
#include <Eigen/Core>
#include "turnstyle/base/status.h"

namespace turnstyle {

inline constexpr int kUnknownLabel = -1;

/// A shape's labels; either may be kUnknownLabel.
struct ShapeLabel {
  int style = kUnknownLabel;
  int function = kUnknownLabel;
  bool complete() const { return style >= 0 && function >= 0; }
  friend bool operator==(const ShapeLabel&, const ShapeLabel&) = default;
};

/// Likelihoods of one query shape (§7.2.1). style(j) = l^{s=j}(x), function(i) = l_{f=i}(x);
/// 0 where the training set cannot say (no function with both a shape of style j and one of
/// another style), which the `*_determined` flags record. `*_by_neighbour`: §7.2.1 determined
/// no label of that side, and its scores are the nearest-neighbour fallback instead.
struct Likelihoods {
  Eigen::VectorXd style, function;
  std::vector<bool> style_determined, function_determined;
  bool style_by_neighbour = false, function_by_neighbour = false;
};

/// How a label was reached, as the JSON outputs name it: "likelihood" (§7.2.1) or
/// "nearest_neighbour" (the fallback of label_likelihoods).
inline const char* label_source(bool by_neighbour) { return by_neighbour ? "nearest_neighbour" : "likelihood"; }

/// The label of largest likelihood among the determined ones, kUnknownLabel when none is.
int most_likely(const Eigen::VectorXd& likelihood, const std::vector<bool>& determined);

/// Likelihoods of a query from its distances to the training shapes (`distances(t)` is
/// d(x, training[t])). Within a function group i: partials d(x, S_i^k) − d(x, S_i^j) over the
/// training shapes of other styles k, combined as mean + min; across groups: mean + max. When
/// several training shapes carry (i, j), d(x, S_i^j) is the smallest of their distances.
/// Training shapes without both labels are ignored. The function likelihood is the same with
/// the roles of style and function exchanged.
/// Fallback (ours, where §7.2.1 is undefined): when no label of one side is determined — one
/// training style, one training function, or one shape per style — that side scores a label by
/// −min d(x, t) over the training shapes t carrying it (nearest neighbour on the distances),
/// determined for the labels some training shape carries, and sets `*_by_neighbour`.
Result<Likelihoods> label_likelihoods(const Eigen::Ref<const Eigen::VectorXd>& distances, std::span<const ShapeLabel> training,
                                      int styles, int functions);

/// label_likelihoods of every query at once: row q of `distances` is query q's distances to
/// the training shapes. Equal to calling label_likelihoods per row; the training set's
/// grouping by label is built once.
Result<std::vector<Likelihoods>> label_likelihoods_per_row(const Eigen::Ref<const Eigen::MatrixXd>& distances,
                                                           std::span<const ShapeLabel> training, int styles, int functions);

/// label_likelihoods with a distance for each side (issue 37): the style side of §7.2.1 and
/// its fallback read `style_distances`, the function side `function_distances` (a learned
/// style and function metric, label_metric.h). With the same vector twice it is the above.
Result<Likelihoods> label_likelihoods(const Eigen::Ref<const Eigen::VectorXd>& function_distances,
                                      const Eigen::Ref<const Eigen::VectorXd>& style_distances, std::span<const ShapeLabel> training,
                                      int styles, int functions);
Result<std::vector<Likelihoods>> label_likelihoods_per_row(const Eigen::Ref<const Eigen::MatrixXd>& function_distances,
                                                           const Eigen::Ref<const Eigen::MatrixXd>& style_distances,
                                                           std::span<const ShapeLabel> training, int styles, int functions);

/// Minimum-cost assignment of rows to distinct columns (any rectangular shape; when rows >
/// columns some rows stay unassigned). Shortest augmenting paths with dual potentials
/// (Jonker–Volgenant / Hungarian), O(min² · max). Costs must be finite.
struct Assignment {
  std::vector<int> column_of_row;  ///< −1 = unassigned
  double cost = 0.0;
};
Result<Assignment> solve_assignment(const Eigen::MatrixXd& cost);

struct SortOptions {
  bool multistep = false;     ///< §7.2.2.1
  double style_weight = 1.0;  ///< cost = −(function_weight · l_f + style_weight · l_s)
  double function_weight = 1.0;
  int max_steps = 1 << 20;    ///< multi-step bound (each step adds one shape)
  /// Multi-step: threads for the inverse problems of one step (0 = all cores); the result
  /// does not depend on it.
  unsigned threads = 1;
  /// Labels no query may get although no training shape carries them (a patient's missing
  /// teeth: the crowns scanned cannot be of those types).
  std::vector<ShapeLabel> unavailable = {};
};

/// Labels of every shape after sorting. A shape is a query when its label is not complete;
/// a known part (say its function) restricts the labels it may get.
struct SortResult {
  std::vector<ShapeLabel> labels;  ///< all shapes; training shapes keep theirs
  std::vector<double> cost;        ///< assignment cost of each query's label (0 for training)
  std::vector<int> added;          ///< multi-step: queries added to the training set, in order
  int steps = 0;                   ///< assignments solved in the multi-step loop
  /// Per shape: its style / function came from the nearest-neighbour fallback of
  /// label_likelihoods (false for training shapes and for a label part known beforehand).
  std::vector<bool> style_by_neighbour, function_by_neighbour;
};

/// Sorts the queries among `labels` (n shapes, `distances` n × n symmetric) into distinct free
/// (style, function) pairs: the labels not carried by a training shape. Costs are negated
/// likelihoods l_{f=i}(x) + l^{s=j}(x) (§7.2.1); multi-step as §7.2.2.1 (see sort.cpp for the
/// choices made where the thesis is terse). Error when some query cannot get a label: fewer
/// free labels fit the queries than there are queries (never a query left without one).
Result<SortResult> sort_shapes(const Eigen::MatrixXd& distances, std::span<const ShapeLabel> labels, int styles, int functions,
                               const SortOptions& options = {});

/// sort_shapes with a distance for each side (issue 37): the function side of §7.2.1 reads
/// `function_distances`, the style side `style_distances`, the multi-step diagonal costs their
/// mean. Passing one matrix twice is the above.
Result<SortResult> sort_shapes(const Eigen::MatrixXd& function_distances, const Eigen::MatrixXd& style_distances,
                               std::span<const ShapeLabel> labels, int styles, int functions, const SortOptions& options = {});

/// Single-step assignment (§7.2.2) from likelihoods already computed: query r gets a distinct
/// label of `pool` compatible with what `known[r]` says of it, minimizing the sum of
/// −(function_weight · l_f + style_weight · l_s) (a style or function beyond a likelihood
/// vector — a new set's style — scores 0). sort_shapes' first step is this. Error when some
/// query cannot get a label (`options.multistep` and `unavailable` are not used here).
struct LabelAssignment {
  std::vector<ShapeLabel> labels;  ///< per query
  std::vector<double> cost;        ///< per query
};
Result<LabelAssignment> assign_labels(std::span<const Likelihoods> likelihoods, std::span<const ShapeLabel> known,
                                      std::span<const ShapeLabel> pool, const SortOptions& options = {});

/// Diagonal cost (Definition 7.3): the mean of d(a, b) over ordered pairs of completely
/// labelled shapes that share exactly one of style and function. NaN if there is no such pair.
double diagonal_cost(const Eigen::MatrixXd& distances, std::span<const ShapeLabel> labels);

/// Consistency scores (eq. 7.4) of one metric: a functions × functions matrix cs(i1, i2) =
/// ‖v(d, i1) − v(d, i2)‖, v(d, i) the distances between the shapes of function i of different
/// styles over the style pairs both functions have, each vector divided by its median. NaN
/// where the functions share fewer than two style pairs; 0 on the diagonal.
Eigen::MatrixXd function_consistency(const Eigen::MatrixXd& distances, std::span<const ShapeLabel> labels, int functions);

/// TCF: the sum of cs(i1, i2) over the defined pairs i1 < i2 (smaller = more consistent).
/// NaN if no pair is defined.
double total_consistency(const Eigen::MatrixXd& consistency);

/// Weights of eq. 7.5 for metrics d_k: weight_k = exp(−2 TCF_k / mean TCF) / σ_k, σ_k the
/// median training distance (at least ¼ of the mean distance, see style.cpp), the mean over the metrics whose TCF is defined. A metric with
/// σ_k = 0, or with no TCF while others have one, gets weight 0. When no TCF is defined (no two
/// functions with two common style pairs) every family of metrics weighs the same: metric k
/// gets exp(−2) / (σ_k · the size of its family), so D_f is an equal-weight sum of each
/// family's mean normalized metric (beyond the thesis, which leaves the case open: one
/// descriptor at four radii would otherwise outvote a global one 4 to 1, and the 56 local
/// histograms D2 56 to 1; model.h's metric_families). `families` gives each metric's family
/// id (empty: every metric its own; a member with σ_k = 0 does not count); `consistency_defined`
/// says which case it was. Error when every metric has σ_k = 0, or when `families` is not one
/// id per metric.
struct ConsistencyWeights {
  Eigen::VectorXd tcf, sigma, weight;
  bool consistency_defined = false;
};
Result<ConsistencyWeights> consistency_weights(std::span<const Eigen::MatrixXd> metrics, std::span<const ShapeLabel> labels,
                                               int functions, std::span<const int> families = {});

/// σ_k of eq. 7.5 from one metric's training distances (every pair, or a uniform sample of
/// pairs): their median, at least ¼ of their mean (see style.cpp); 0 for none.
double metric_scale(std::vector<double> distances);

/// The weights of eq. 7.5 from each metric's TCF_k (NaN = undefined) and σ_k, combined as
/// consistency_weights describes (what learning from a sample of pairs uses).
Result<ConsistencyWeights> weights_from_consistency(const Eigen::VectorXd& tcf, const Eigen::VectorXd& sigma,
                                                    std::span<const int> families = {});

/// D_f = Σ_k weight_k · d_k (eq. 7.5) for matrices of one shape (training × training, or the
/// rows of queries against the training set).
Result<Eigen::MatrixXd> combine_metrics(std::span<const Eigen::MatrixXd> metrics, const ConsistencyWeights& weights);

enum class ReplacementStrategy { kAverage, kWeighted, kBest };
const char* strategy_name(ReplacementStrategy strategy);
Result<ReplacementStrategy> parse_strategy(const char* name);

struct ReplacementCandidate {
  int style = kUnknownLabel;
  int library_index = -1;  ///< the library shape of that style and the missing function
  double score = 0.0;      ///< estimated dissimilarity of the style to the patient's (smaller is better)
};

/// Ranks the library's styles as donors of `missing_function` for a patient (§7.3.2, §7.5.3).
/// `patient_to_library` is D_f between the patient's shapes (rows, functions in
/// `patient_functions`) and the library (columns, `library_labels`); `library_consistency` is
/// function_consistency of D_f on the library. Average: the mean over the patient's
/// functions of D_f(S_i^j, Q_i) (a mean rather than the thesis's sum, so that styles missing a
/// function are not favoured); weighted: the same with weights exp(−2 cs^{q,i} / mean cs^{q,i});
/// best: D_f for the patient function with the smallest cs^{q,i}. Ascending by score.
Result<std::vector<ReplacementCandidate>> rank_replacements(const Eigen::MatrixXd& patient_to_library,
                                                            std::span<const int> patient_functions,
                                                            std::span<const ShapeLabel> library_labels,
                                                            const Eigen::MatrixXd& library_consistency, int missing_function,
                                                            ReplacementStrategy strategy);

/// The ranking a known missing shape would give: library styles of `missing_function` by
/// their distance to it (`missing_to_library`, one D_f row), ascending.
Result<std::vector<ReplacementCandidate>> true_replacement_ranking(const Eigen::Ref<const Eigen::VectorXd>& missing_to_library,
                                                                   std::span<const ShapeLabel> library_labels,
                                                                   int missing_function);

}  // namespace turnstyle
