// A trained style/function model (thesis chapter 7): the labelled training shapes' features
// (never their meshes), the metrics between them, the measurement error of the histogram
// descriptors (§7.4.2), the consistency weights and the combined metric D_f (§7.3.1). A query
// is compared with the model from its features alone. Stored as a versioned, checksummed
// binary file ("TSMD") that is validated on load.
#pragma once
#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>
#include <Eigen/Core>
#include "turnstyle/base/bytes.h"
#include "turnstyle/base/limits.h"
#include "turnstyle/base/status.h"
#include "turnstyle/decide/label_metric.h"
#include "turnstyle/decide/style.h"
#include "turnstyle/shape/feature_blob.h"
#include "turnstyle/shape/features.h"

namespace turnstyle {

/// Which dissimilarities a model combines: the outline CTIW distance (§7.4.1), the 3D
/// descriptors (56 local + D2, §7.4.2, and the spectral metrics when the features have them),
/// all of these, or the spectral metrics alone — ShapeDNA (§3.4.3) and the ADF signature, both
/// invariant to isometries: what tells one body in other poses from another.
enum class MetricSet { kOutline, kDescriptors, kAll, kSpectral };
const char* metric_set_name(MetricSet set);  ///< "outline", "3d", "all", "spectral"
Result<MetricSet> parse_metric_set(const std::string& name);
/// The default feature options with what `set` needs computed: the outline for kOutline and
/// kAll, the 3D descriptors for kDescriptors and kAll, the spectral features for kSpectral or
/// when `spectral`.
FeatureOptions metric_feature_options(MetricSet set, bool spectral);
/// The family id of each metric of `names` (metric_names order), for consistency_weights: one
/// measurement at several scales is one family — the outline CTIW at unit height and at unit
/// width, each of the 17 local descriptors at its radii ("curvature_min@…") — and each
/// global metric (D2, ShapeDNA, the ADF signature) is a family of its own.
std::vector<int> metric_families(const std::vector<std::string>& names);

/// How outline curves are compared. The thesis scales every outline to unit height (§7.5.1),
/// which hides a piece's proportions — how tall it stands against its own width — and those
/// tell real sets apart: on the real chess sets (docs/results.md) the second CTIW halves the
/// style mismatches of the thesis's protocol.
enum class OutlineMetrics : std::uint32_t {
  kUnitHeight = 0,      ///< "outline_ctiw" alone (the thesis; every model of file version 1)
  kHeightAndWidth = 1,  ///< and "outline_ctiw_width": the CTIW of the curves at unit width
};
const char* outline_metrics_name(OutlineMetrics outline);  ///< "height", "height+width"
Result<OutlineMetrics> parse_outline_metrics(const std::string& name);

/// The metric names of a set for features computed with `features`, in the order
/// metric_distances returns them: "outline_ctiw" (and "outline_ctiw_width"), the descriptors
/// (descriptor_name), "shape_dna".
std::vector<std::string> metric_names(MetricSet set, const FeatureOptions& features, OutlineMetrics outline = OutlineMetrics::kHeightAndWidth);

struct TrainingShape {
  std::string path;
  std::string style, function;  ///< both required
  ShapeFeatures features;
};

struct ModelOptions {
  MetricSet metrics = MetricSet::kAll;
  unsigned threads = 0;  ///< pairwise distances in parallel (0 = hardware concurrency)
  OutlineMetrics outline = OutlineMetrics::kHeightAndWidth;
};

struct Model {
  /// 2: the outline metrics are stored (version 1 files are read as kUnitHeight). 3: 3D
  /// descriptors of DescriptorSet version 2 (older files are read only without descriptors).
  /// 4: the ADF signature in the spectral block (older files are read only without it).
  /// 5: the label metric (older files are read with none learned: both sides D_f).
  /// 6: the label metric says which learned sides were carried from a prior (SideMetric::carried).
  static constexpr std::uint32_t kVersion = 6;
  static constexpr FormatVersions kFormat{"TSMD", "model", kVersion, 3, 4};  ///< read_format_header's gate
  FeatureOptions features;  ///< what every query's features must be computed with
  MetricSet metric_set = MetricSet::kAll;
  OutlineMetrics outline_metrics = OutlineMetrics::kHeightAndWidth;  ///< with an outline metric set
  std::vector<std::string> style_names, function_names;  ///< id → name, in order of first appearance
  std::vector<std::string> paths;
  std::vector<ShapeLabel> labels;
  std::vector<ShapeFeatures> shapes;
  std::vector<std::string> metric_names;  ///< e.g. "outline_ctiw", "curvature_min@0.04", "d2", "shape_dna"
  Eigen::MatrixXd descriptor_error;       ///< kDescriptorCount × bins (empty without descriptors)
  ConsistencyWeights weights;             ///< per metric
  Eigen::MatrixXd combined;               ///< D_f between the training shapes, n × n
  Eigen::MatrixXd function_consistency;   ///< cs(i1, i2) of D_f, functions × functions
  /// The function and the style metric (label_metric.h) the likelihoods of each side read; a
  /// side not learned has D_f's weights.
  LabelMetric label_metric;
  /// D_function and D_style between the training shapes, n × n (D_f where not learned).
  Eigen::MatrixXd function_combined, style_combined;

  std::size_t size() const { return labels.size(); }
  /// Id of a name, kUnknownLabel for "" and an error for a name the model does not know.
  Result<int> style_id(const std::string& name) const;
  Result<int> function_id(const std::string& name) const;
};

/// Trains a model: validates the shapes (labels present, every feature the metric set needs),
/// computes the measurement error, every metric between every pair, TCF weights and D_f.
/// `metrics`, when given, receives those per-metric matrices (what training_metrics would
/// compute again: a CTIW pair costs milliseconds).
Result<Model> train_model(std::vector<TrainingShape> shapes, const FeatureOptions& features, const ModelOptions& options = {},
                          std::vector<Eigen::MatrixXd>* metrics = nullptr);

/// A model of `shapes` with the metric (feature options, metric set, measurement error and
/// consistency weights) of `metric` instead of one learned from them: the metrics and D_f
/// between every pair, and the function consistency of D_f. Given train_model's metric of the
/// same shapes it is train_model's model. What a learned library becomes for sort and serve.
Result<Model> model_with_metric(std::vector<TrainingShape> shapes, const Model& metric, unsigned threads = 0);

/// A model of `shapes` under `metric` for queries only: the metric's weights, label metric,
/// measurement error and function consistency (by function name; NaN where it has none), and
/// no D_f between the shapes. What classify, single-step group sorting and replacement read
/// (not multi-step sorting, which needs model_with_metric); it costs the shapes, nothing more.
/// A library's shapes near a group of scans become one (library_neighbourhood.h).
Result<Model> query_model(std::vector<TrainingShape> shapes, const Model& metric);

/// Learning from a sample of a large library's shapes (library_model.h): the weights of eq.
/// 7.5 with TCF_k from every same-function pair of different styles in `sample` and σ_k from
/// `sigma_pairs` pairs drawn uniformly (every pair when there are fewer), the measurement error
/// from the sample, and the function consistency of D_f on the same-function pairs. The model
/// returned keeps no shapes (no D_f between training shapes): it is the metric a library query
/// combines distances with. With every pair drawn it has train_model's weights.
Result<Model> learn_from_sample(std::vector<TrainingShape> sample, const FeatureOptions& features, const ModelOptions& options,
                                std::size_t sigma_pairs, std::uint64_t seed = 1);

/// The label metric of `model` (its weights, σ's and labels) from the per-metric training
/// matrices, with D_function and D_style between its shapes: what training does after eq. 7.5.
Status learn_model_label_metric(Model& model, std::span<const Eigen::MatrixXd> metrics);

/// Whether `prior` can lend its label metric to `model`: the same feature options and metrics,
/// and at least one side learned; otherwise an error saying which.
Status check_prior(const Model& model, const Model& prior);

/// For each side `model`'s own labels did not learn, the label metric of a model trained on
/// other shapes (`prior`, a lab's labelled library) carried to `model` (carry_label_metric
/// with the model's σ's), then D_function and D_style between its shapes from its training
/// matrices `metrics`. Returns which sides now read the prior's metric. Error as check_prior.
struct CarriedSides {
  bool function = false, style = false;
};
Result<CarriedSides> carry_model_label_metric(Model& model, std::span<const Eigen::MatrixXd> metrics, const Model& prior);

/// Each metric between every pair of the model's shapes (metric_names order), n × n each:
/// what D_f was combined from, recomputed (models store D_f only).
Result<std::vector<Eigen::MatrixXd>> training_metrics(const Model& model, unsigned threads = 0);

/// Each metric between one query and every model shape: metrics × n.
Result<Eigen::MatrixXd> metric_distances(const Model& model, const ShapeFeatures& query);
/// Each metric between two query shapes (metrics).
Result<Eigen::VectorXd> metric_distances(const Model& model, const ShapeFeatures& a, const ShapeFeatures& b);
/// D_f from a query to every model shape (n).
Result<Eigen::VectorXd> combined_distances(const Model& model, const ShapeFeatures& query);

/// D_f over the model's shapes followed by `queries`, (n + q) × (n + q), with D_function and
/// D_style over the same shapes (what sorting a batch needs): the model blocks taken from the
/// model, the rest computed on `threads` threads, each pair's metrics once; a side the model
/// did not learn is left empty (its side is D_f).
struct BatchDistances {
  Eigen::MatrixXd combined, function, style;
  const Eigen::MatrixXd& function_side() const { return function.size() > 0 ? function : combined; }
  const Eigen::MatrixXd& style_side() const { return style.size() > 0 ? style : combined; }
};
Result<BatchDistances> batch_matrices(const Model& model, std::span<const ShapeFeatures> queries, unsigned threads = 0);

/// Independent style/function labels of one query (§7.2.1): the most likely of each, from
/// D_f to the model's shapes, or the nearest neighbour's where the model cannot determine a
/// likelihood (`likelihoods.*_by_neighbour`, see label_likelihoods).
struct Classification {
  int style = kUnknownLabel, function = kUnknownLabel;
  Likelihoods likelihoods;
  Eigen::VectorXd distances;  ///< D_f to each model shape (what a group decision reuses)
  /// D_function and D_style to each model shape: what the likelihoods' two sides read (equal
  /// to `distances` for a side the model did not learn).
  Eigen::VectorXd function_distances, style_distances;
  int nearest = -1;           ///< the model shape nearest on D_f
  /// weight_k · d_k(query, nearest) per metric (metric_names order): what D_f to the nearest
  /// shape is made of, i.e. which descriptors decided.
  Eigen::VectorXd nearest_contributions;
};
Result<Classification> classify(const Model& model, const ShapeFeatures& query);

/// The style name sort_with_model gives queries that no free label of the model can take.
inline constexpr const char* kNewStyleName = "new";

/// Queries sorted among a model's shapes under the uniqueness constraint (§7.2.2).
struct ModelSort {
  SortResult sorted;                     ///< the model's shapes first, then the queries
  std::vector<std::string> style_names;  ///< the model's, then new styles the queries named
  std::vector<ShapeLabel> given;         ///< labels the sort was given (model shapes, then queries)
};
/// sort_shapes over the model's shapes and `queries`, each query restricted by the labels it
/// is given (`styles[i]`, `functions[i]`; "" = free). A style the model does not know joins
/// the label space (a new set or patient sorted into the model's functions); a function it
/// does not know is an error naming the query. When the model carries every label of its
/// space and no query is given a style, the queries are one new style, kNewStyleName (a
/// patient's crowns against a library of mouths: each gets a distinct tooth type).
Result<ModelSort> sort_with_model(const Model& model, std::span<const ShapeFeatures> queries, std::span<const std::string> styles,
                                  std::span<const std::string> functions, bool multistep, unsigned threads = 0);

/// The consistency weights' part of a model file (the flag, TCF with −1 for undefined, σ,
/// weights), as the library's learned model (library_model.h) stores them too; reading checks
/// one entry per metric of `metrics`.
void write_consistency_weights(ByteWriter& w, const ConsistencyWeights& weights);
Result<ConsistencyWeights> read_consistency_weights(ByteReader& r, std::size_t metrics);
/// The outline metrics of a file of `version` (model and library model alike): stored from
/// version 2 on, kUnitHeight before.
Result<OutlineMetrics> read_outline_metrics(ByteReader& r, std::uint32_t version);
/// What a model file and a library model both hold after their format header: the metric
/// set, the outline metrics (from version 2), the style and the function names. Reading sets
/// `model.metric_names` from them; `what` names the file in errors.
void write_metric_header(ByteWriter& w, const Model& model);
/// The label metric's part of a model file (from version 5) and of a library model: which
/// sides were learned, and for each its weights, rates, triple count and, where `training`
/// holds a matrix, the training distances (shapes × shapes).
void write_label_metric(ByteWriter& w, const LabelMetric& metric, std::array<const Eigen::MatrixXd*, 2> training);
/// `carried_flags`: the file may mark learned sides as carried (model files from version 6).
Status read_label_metric(ByteReader& r, std::size_t metrics, std::size_t shapes, LabelMetric& metric, std::array<Eigen::MatrixXd*, 2> training,
                         bool carried_flags = false);
Status read_metric_header(ByteReader& r, std::uint32_t version, const std::string& what, Model& model);

std::vector<std::uint8_t> serialize(const Model& model);
Result<Model> deserialize_model(std::span<const std::uint8_t> bytes, const Limits& limits = {});

}  // namespace turnstyle
