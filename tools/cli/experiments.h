// Internal to the turnstyle CLI: the thesis's experiment protocols (§7.5), shared by
// `turnstyle experiment` and `turnstyle demo`.
#pragma once
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "turnstyle/decide/label_metric.h"
#include "turnstyle/decide/model.h"
#include "turnstyle/decide/style.h"

namespace turnstyle::cli {

/// Mismatches of one run of the chess protocol (Tables 7.3 / 7.4): the training set is style
/// `style` and function `function` complete; every other shape is sorted.
struct RunMismatch {
  int style = 0, function = 0;
  int total = 0, function_wrong = 0, style_wrong = 0;
  /// Over the run's unknowns: confusion[true function · functions + assigned function].
  std::vector<int> confusion;
};

/// The dissimilarities one run sorts with: the function side's and the style side's of §7.2.1
/// (`style` empty: the function side's serves both).
struct RunMatrices {
  Eigen::MatrixXd function, style;
};
/// The dissimilarities of one run, given that run's training labels (unknowns empty).
using RunDistances = std::function<Result<RunMatrices>(const std::vector<ShapeLabel>& known)>;

/// Every choice of one training style and one training function (styles × functions runs),
/// each sorted single-step or multi-step with `distances(its training labels)`, on `threads`
/// threads: the one run loop of the protocol.
Result<std::vector<RunMismatch>> chess_protocol(const RunDistances& distances, const std::vector<ShapeLabel>& truth, int styles,
                                                int functions, bool multistep, unsigned threads);

/// The protocol with one D_f for every run.
Result<std::vector<RunMismatch>> chess_protocol(const Eigen::MatrixXd& distances, const std::vector<ShapeLabel>& truth, int styles,
                                                int functions, bool multistep, unsigned threads);
/// The protocol with one function distance and one style distance for every run.
Result<std::vector<RunMismatch>> chess_protocol(const RunMatrices& distances, const std::vector<ShapeLabel>& truth, int styles,
                                                int functions, bool multistep, unsigned threads);

/// The same protocol with D_f learned in each run from that run's training labels alone (eq. 7.5
/// on the known shapes; `metrics` are the per-metric matrices, `families` their metric_families),
/// so that no label of an unknown shape reaches the weights, and the function and style metrics
/// `train` on the known shapes would learn (none: one set and one function known give each side
/// a single reference group, label_metric.h). With a `prior` (a model trained on other labelled
/// sets), a side the run does not learn reads the prior's learned side carried to the run's
/// shapes (carry_label_metric, with the run's σ's and scale): a lab's labelled library.
Result<std::vector<RunMismatch>> chess_protocol_training_weights(const std::vector<Eigen::MatrixXd>& metrics, std::span<const int> families,
                                                                 const std::vector<ShapeLabel>& truth, int styles, int functions,
                                                                 bool multistep, unsigned threads, const Model* prior = nullptr);

/// Where the chess experiment's consistency weights come from: every label (the thesis's
/// §7.5.6) or each run's training labels.
enum class ChessWeights { kAllLabels, kTrainingLabels };

/// Mean of the three counts over runs.
Eigen::Vector3d mean_mismatches(const std::vector<RunMismatch>& runs);

/// The runs as a text table in the form of Table 7.3: rows = training style, columns =
/// training function, cells "total/function/style", then the means.
std::string mismatch_table(const std::vector<RunMismatch>& runs, const std::vector<std::string>& styles,
                           const std::vector<std::string>& functions);
nlohmann::json mismatch_json(const std::vector<RunMismatch>& runs, const std::vector<std::string>& styles,
                             const std::vector<std::string>& functions);

/// The chess experiment on a dataset folder: features of every piece, a model over all of them
/// (consistency weights learned with all labels known, as §7.5.6 does, or per run from its
/// training labels), then the protocol.
struct ChessExperiment {
  Model model;  ///< its `combined` is the D_f every run sorts with (with every label known)
  std::vector<Eigen::MatrixXd> metrics;  ///< each metric between every pair of the model's shapes
  std::vector<RunMismatch> single, multistep;
  ChessWeights weights = ChessWeights::kAllLabels;
  std::vector<FeatureVerdict> verdicts;  ///< per model shape (run_chess_experiment)
};
/// With a `prior` (training weights only), its label metric is carried to each run as
/// chess_protocol_training_weights describes; an error when its metrics are not the
/// experiment's, or when it was trained on a set of the data (a figure measured on what it
/// learned from).
Result<ChessExperiment> chess_experiment(std::vector<TrainingShape> shapes, const FeatureOptions& features, MetricSet metrics,
                                         unsigned threads, ChessWeights weights = ChessWeights::kAllLabels,
                                         OutlineMetrics outline = OutlineMetrics::kHeightAndWidth, const Model* prior = nullptr);
Result<ChessExperiment> run_chess_experiment(const std::string& manifest, MetricSet metrics, unsigned threads, bool quiet,
                                             ChessWeights weights = ChessWeights::kAllLabels,
                                             OutlineMetrics outline = OutlineMetrics::kHeightAndWidth, const Model* prior = nullptr);
/// What the report of a chess experiment shows as its distance heatmap: D_f of every label in
/// the §7.5.6 setting; in the training setting, which learns nothing from labels beyond each
/// run's, the equal-family-weight sum of the metrics with σ's from every pair (no label read);
/// `metrics` are the model's per-metric matrices (ChessExperiment::metrics).
Result<Eigen::MatrixXd> label_free_distances(const Model& model, const std::vector<Eigen::MatrixXd>& metrics);
/// Leave-sets-out evaluation of the chess protocol: the sets (styles) dealt into `folds`
/// groups (style s into fold s mod folds, in the model's style order); for each fold, the
/// weights of eq. 7.5 are learned with every label of the other folds' sets, and the protocol
/// runs on the fold's own sets alone with D_f of those weights. `baseline_*` are the same
/// runs with each run's training labels as the only labels (equal family weights where eq. 7.5
/// is undefined): what learning from the other sets adds, on the same runs. `label_*` are the
/// runs with the function and style metrics learned on the other folds' sets (label_metric.h)
/// for the two sides of §7.2.1.
struct SetFold {
  std::vector<std::string> test_sets, learned_on;
  ConsistencyWeights weights;  ///< learned on `learned_on`
  LabelMetric label_metric;    ///< learned on `learned_on`, falling back to `weights`
  int unknowns = 0;            ///< unknown shapes per run
  std::vector<RunMismatch> single, multistep, baseline_single, baseline_multistep, label_single, label_multistep;
};
Result<std::vector<SetFold>> chess_leave_sets_out(const Model& model, const std::vector<Eigen::MatrixXd>& metrics, int folds,
                                                  unsigned threads);
/// The fraction of the unknowns mismatched (total, function, style) over every run of the folds.
Eigen::Vector3d mismatch_fractions(const std::vector<SetFold>& folds, std::vector<RunMismatch> SetFold::*runs);

/// Labelled shapes with features of every manifest row (features as `options`); with
/// `verdicts`, each row's verdict too.
Result<std::vector<TrainingShape>> labelled_features(const std::string& manifest, const FeatureOptions& options, unsigned threads,
                                                     bool quiet, std::vector<FeatureVerdict>* verdicts = nullptr);

/// The teeth experiment (§7.5.2–7.5.3) on a dataset written by `synth teeth`.
struct ReplacementScore {
  std::string strategy;
  int queries = 0, top_is_counterpart = 0;  ///< the mirror side, or the duplicate mouth's teeth
};
struct TeethExperiment {
  Model model;                              ///< 3D descriptors over every tooth, weights from all
  double tcf_equal_weights = 0;             ///< TCF of the equal-weight average of the metrics
  std::vector<std::pair<std::string, double>> subset_tcf;  ///< training styles → TCF of D_f on all
  std::vector<ReplacementScore> replacement;  ///< average, weighted, best, true
  /// One example query's rankings for the report: query style, missing function, strategy → styles.
  std::string example_style, example_function;
  std::vector<std::pair<std::string, std::vector<std::pair<std::string, double>>>> example_rankings;
  /// Each style in turn a new patient: its crowns sorted as one new style against the others
  /// (§7.2.2, with the function and style metrics learned on the others alone, as `train` on
  /// them would), one run per style; `confusion` holds
  /// its tooth types (true × sorted), `function_wrong` the wrong ones.
  std::vector<RunMismatch> new_patient;
  std::vector<FeatureVerdict> verdicts;  ///< per model shape (cmd_experiment_teeth)
};
/// Features for the teeth experiment: 3D descriptors only (crowns are not rotationally symmetric).
FeatureOptions teeth_features();
Result<TeethExperiment> teeth_experiment(std::vector<TrainingShape> shapes, const FeatureOptions& features, unsigned threads);
/// Where `experiment teeth --report` writes, and what it names.
struct TeethReportPlace {
  std::string dir, data, command;
};
int cmd_experiment_teeth(const std::string& manifest, unsigned threads, bool quiet, bool json, const std::optional<TeethReportPlace>& report);

int cmd_experiment(const std::vector<std::string>& args);

}  // namespace turnstyle::cli
