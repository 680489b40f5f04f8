#include "turnstyle/decide/model.h"

#include "turnstyle/shape/feature_blob.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <set>
#include <unordered_map>

#include "turnstyle/base/bytes.h"
#include "turnstyle/base/parallel.h"
#include "turnstyle/base/random.h"
#include "turnstyle/shape/curves.h"
#include "turnstyle/shape/outline.h"
#include "turnstyle/spectral/diffusion.h"

namespace turnstyle {
namespace {

bool uses_outline(MetricSet s) { return s == MetricSet::kOutline || s == MetricSet::kAll; }
bool uses_descriptors(MetricSet s) { return s == MetricSet::kDescriptors || s == MetricSet::kAll; }
/// The spectral metrics: the set of them alone, or with the 3D descriptors when computed.
bool uses_spectral(MetricSet s, const FeatureOptions& f) { return s == MetricSet::kSpectral || (uses_descriptors(s) && f.spectral); }

}  // namespace

std::vector<std::string> metric_names(MetricSet set, const FeatureOptions& f, OutlineMetrics outline) {
  std::vector<std::string> names;
  if (uses_outline(set)) names.push_back("outline_ctiw");
  if (uses_outline(set) && outline == OutlineMetrics::kHeightAndWidth) names.push_back("outline_ctiw_width");
  if (uses_descriptors(set)) {
    for (int k = 0; k < kDescriptorCount; ++k) names.push_back(descriptor_name(k));
  }
  if (uses_spectral(set, f)) {
    names.push_back("shape_dna");
    names.push_back("adf_signature");
  }
  return names;
}

namespace {

Status check_features(const ShapeFeatures& s, MetricSet set, const FeatureOptions& f, const std::string& who) {
  if (uses_outline(set) && (!s.outline || s.outline->rows() < 2 || s.outline->cols() != 2)) {
    return Status(ErrorCode::kInvalidArgument, who + ": no outline curve (the metric set needs one)");
  }
  if (uses_descriptors(set)) {
    if (!s.descriptors || s.descriptors->first.rows() != kDescriptorCount || s.descriptors->bins != f.descriptor_bins) {
      return Status(ErrorCode::kInvalidArgument, who + ": no descriptor histograms with " + std::to_string(f.descriptor_bins) + " bins");
    }
  }
  if (uses_spectral(set, f)) {
    if (!s.shape_dna || s.shape_dna->size() != f.shape_dna_count) {
      return Status(ErrorCode::kInvalidArgument, who + ": no ShapeDNA of " + std::to_string(f.shape_dna_count) + " eigenvalues");
    }
    if (!s.adf_signature || s.adf_signature->size() != kAdfSignatureSize) {
      return Status(ErrorCode::kInvalidArgument, who + ": no ADF signature of " + std::to_string(kAdfSignatureSize) + " values");
    }
  }
  return Status();
}

/// All metrics between two shapes, in metric_names order.
Result<Eigen::VectorXd> pair_metrics(const Model& m, const ShapeFeatures& a, const ShapeFeatures& b) {
  Eigen::VectorXd out(static_cast<Eigen::Index>(m.metric_names.size()));
  Eigen::Index k = 0;
  if (uses_outline(m.metric_set)) {
    CtiwOptions co;
    co.resolution = m.features.ctiw_resolution;
    co.with_path = false;
    TS_ASSIGN_OR_RETURN(Warping w, ctiw_distance(*a.outline, *b.outline, co));
    out(k++) = w.distance;
    if (m.outline_metrics == OutlineMetrics::kHeightAndWidth) {
      TS_ASSIGN_OR_RETURN(const Curve wa, unit_width_curve(*a.outline));
      TS_ASSIGN_OR_RETURN(const Curve wb, unit_width_curve(*b.outline));
      TS_ASSIGN_OR_RETURN(Warping ww, ctiw_distance(wa, wb, co));
      out(k++) = ww.distance;
    }
  }
  if (uses_descriptors(m.metric_set)) {
    out.segment(k, kDescriptorCount) = descriptor_distances(*a.descriptors, *b.descriptors, m.descriptor_error);
    k += kDescriptorCount;
  }
  if (uses_spectral(m.metric_set, m.features)) {
    out(k++) = shape_dna_distance(*a.shape_dna, *b.shape_dna);
    out(k++) = adf_signature_distance(*a.adf_signature, *b.adf_signature);
  }
  return out;
}

Result<int> id_of(const std::vector<std::string>& names, const std::string& name, const char* kind) {
  if (name.empty()) return kUnknownLabel;
  const auto it = std::find(names.begin(), names.end(), name);
  if (it == names.end()) return Status(ErrorCode::kNotFound, std::string(kind) + " '" + name + "' is not in the model");
  return static_cast<int>(it - names.begin());
}

int intern(std::vector<std::string>& names, const std::string& name) {
  const auto it = std::find(names.begin(), names.end(), name);
  if (it != names.end()) return static_cast<int>(it - names.begin());
  names.push_back(name);
  return static_cast<int>(names.size()) - 1;
}

/// D_f and its function consistency from the per-metric training matrices.
Status finish_training(Model& m, const std::vector<Eigen::MatrixXd>& metrics) {
  TS_ASSIGN_OR_RETURN(m.weights, consistency_weights(metrics, m.labels, static_cast<int>(m.function_names.size()), metric_families(m.metric_names)));
  TS_ASSIGN_OR_RETURN(m.combined, combine_metrics(metrics, m.weights));
  m.function_consistency = function_consistency(m.combined, m.labels, static_cast<int>(m.function_names.size()));
  return learn_model_label_metric(m, metrics);
}

/// D_function and D_style of a model whose label metric is set, from its training matrices.
Status label_matrices(Model& m, std::span<const Eigen::MatrixXd> metrics) {
  m.function_combined = m.combined;
  m.style_combined = m.combined;
  if (m.label_metric.function.learned) {
    TS_ASSIGN_OR_RETURN(m.function_combined, side_distances(metrics, m.label_metric.function));
  }
  if (m.label_metric.style.learned) {
    TS_ASSIGN_OR_RETURN(m.style_combined, side_distances(metrics, m.label_metric.style));
  }
  return Status();
}

}  // namespace

Status learn_model_label_metric(Model& m, std::span<const Eigen::MatrixXd> metrics) {
  TS_ASSIGN_OR_RETURN(m.label_metric, learn_label_metric(metrics, m.labels, m.weights));
  return label_matrices(m, metrics);
}

Status check_prior(const Model& m, const Model& prior) {
  if (!(prior.features == m.features) || prior.metric_names != m.metric_names) {
    return Status(ErrorCode::kInvalidArgument, "the prior model's features or metrics are not this model's (" + std::to_string(prior.metric_names.size()) +
                                                   " metrics against " + std::to_string(m.metric_names.size()) + "): train both with the same descriptor options");
  }
  if (!prior.label_metric.learned()) return Status(ErrorCode::kInvalidArgument, "the prior model learned no function or style metric");
  return Status();
}

Result<CarriedSides> carry_model_label_metric(Model& m, std::span<const Eigen::MatrixXd> metrics, const Model& prior) {
  TS_RETURN_IF_ERROR(check_prior(m, prior));
  TS_ASSIGN_OR_RETURN(const LabelMetric carried, carry_label_metric(prior.label_metric, prior.weights.sigma, metrics, m.weights));
  CarriedSides sides;
  if (!m.label_metric.function.learned && carried.function.learned) m.label_metric.function = carried.function, sides.function = true;
  if (!m.label_metric.style.learned && carried.style.learned) m.label_metric.style = carried.style, sides.style = true;
  TS_RETURN_IF_ERROR(label_matrices(m, metrics));
  return sides;
}

const char* metric_set_name(MetricSet set) {
  switch (set) {
    case MetricSet::kOutline: return "outline";
    case MetricSet::kDescriptors: return "3d";
    case MetricSet::kAll: return "all";
    case MetricSet::kSpectral: return "spectral";
  }
  return "?";
}

const char* outline_metrics_name(OutlineMetrics outline) {
  switch (outline) {
    case OutlineMetrics::kUnitHeight: return "height";
    case OutlineMetrics::kHeightAndWidth: return "height+width";
  }
  return "?";
}

Result<OutlineMetrics> parse_outline_metrics(const std::string& name) {
  for (OutlineMetrics o : {OutlineMetrics::kUnitHeight, OutlineMetrics::kHeightAndWidth}) {
    if (name == outline_metrics_name(o)) return o;
  }
  return Status(ErrorCode::kInvalidArgument, "unknown outline metrics '" + name + "' (height, height+width)");
}

Result<MetricSet> parse_metric_set(const std::string& name) {
  for (MetricSet s : {MetricSet::kOutline, MetricSet::kDescriptors, MetricSet::kAll, MetricSet::kSpectral}) {
    if (name == metric_set_name(s)) return s;
  }
  return Status(ErrorCode::kInvalidArgument, "unknown descriptor set '" + name + "' (outline, 3d, all, spectral)");
}

FeatureOptions metric_feature_options(MetricSet set, bool spectral) {
  FeatureOptions o;
  o.outline = uses_outline(set);
  o.descriptors = uses_descriptors(set);
  o.spectral = spectral || set == MetricSet::kSpectral;
  return o;
}

std::vector<int> metric_families(const std::vector<std::string>& names) {
  std::vector<int> out;
  std::vector<std::string> seen;  // family keys in order of first appearance
  for (const std::string& name : names) {
    const std::string key = name.rfind("outline_", 0) == 0 ? "outline" : name.substr(0, name.find('@'));
    out.push_back(intern(seen, key));
  }
  return out;
}

Result<int> Model::style_id(const std::string& name) const { return id_of(style_names, name, "style"); }
Result<int> Model::function_id(const std::string& name) const { return id_of(function_names, name, "function"); }

Result<ModelSort> sort_with_model(const Model& model, std::span<const ShapeFeatures> queries, std::span<const std::string> styles,
                                  std::span<const std::string> functions, bool multistep, unsigned threads) {
  if (styles.size() != queries.size() || functions.size() != queries.size()) {
    return Status(ErrorCode::kInvalidArgument, "sort: one style and one function label (or \"\") per query");
  }
  ModelSort out;
  out.style_names = model.style_names;
  out.given = model.labels;
  // Every label of the model's space carried (a library of whole sets or mouths) and no style
  // named: the queries are one new style, each of a distinct function (a new set, a patient).
  const bool full = model.size() == model.style_names.size() * model.function_names.size() &&
                    std::all_of(styles.begin(), styles.end(), [](const std::string& s) { return s.empty(); });
  for (std::size_t i = 0; i < queries.size(); ++i) {
    int s = kUnknownLabel;
    if (styles[i].empty() && full) {
      const auto it = std::find(out.style_names.begin(), out.style_names.end(), kNewStyleName);
      s = static_cast<int>(it - out.style_names.begin());
      if (it == out.style_names.end()) out.style_names.push_back(kNewStyleName);
    } else if (!styles[i].empty()) {
      const auto it = std::find(out.style_names.begin(), out.style_names.end(), styles[i]);
      s = static_cast<int>(it - out.style_names.begin());
      if (it == out.style_names.end()) out.style_names.push_back(styles[i]);
    }
    auto f = model.function_id(functions[i]);
    if (!f.ok()) return f.status().with_context("query " + std::to_string(i + 1));
    out.given.push_back({s, *f});
  }
  TS_ASSIGN_OR_RETURN(const BatchDistances d, batch_matrices(model, queries, threads));
  TS_ASSIGN_OR_RETURN(out.sorted, sort_shapes(d.function_side(), d.style_side(), out.given, static_cast<int>(out.style_names.size()),
                                              static_cast<int>(model.function_names.size()), {.multistep = multistep}));
  return out;
}

namespace {

/// A model's shapes, labels and measurement error, validated: everything of training but the
/// metrics between the shapes. `error`, when given and not empty: the measurement error to use
/// (a learned metric's) instead of the one of these shapes.
Result<Model> prepare_model(std::vector<TrainingShape> shapes, const FeatureOptions& features, const ModelOptions& options,
                            const Eigen::MatrixXd* error = nullptr) {
  if (shapes.size() < 2) return Status(ErrorCode::kInvalidArgument, "training needs at least two shapes");
  Model m;
  m.features = features;
  m.metric_set = options.metrics;
  m.outline_metrics = options.outline;
  m.metric_names = metric_names(options.metrics, features, options.outline);
  std::set<std::pair<int, int>> seen;  // a label given twice
  for (TrainingShape& s : shapes) {
    if (s.style.empty() || s.function.empty()) {
      return Status(ErrorCode::kInvalidArgument, "training shape '" + s.path + "' lacks a style or function label");
    }
    TS_RETURN_IF_ERROR(check_features(s.features, options.metrics, features, "training shape '" + s.path + "'"));
    const ShapeLabel label{intern(m.style_names, s.style), intern(m.function_names, s.function)};
    if (!seen.emplace(label.style, label.function).second) {
      return Status(ErrorCode::kInvalidArgument, "training shapes share the label (" + s.style + ", " + s.function + "): '" + s.path + "'");
    }
    m.labels.push_back(label);
    m.paths.push_back(s.path);
    m.shapes.push_back(std::move(s.features));
  }
  if (uses_descriptors(options.metrics) && error != nullptr && error->size() > 0) {
    const DescriptorSet& first = *m.shapes.front().descriptors;
    if (error->rows() != first.first.rows() || error->cols() != first.bins) {
      return Status(ErrorCode::kInvalidArgument, "the metric's measurement error has another shape than the shapes' descriptors");
    }
    m.descriptor_error = *error;
  } else if (uses_descriptors(options.metrics)) {
    std::vector<DescriptorSet> sets;
    for (const ShapeFeatures& f : m.shapes) sets.push_back(*f.descriptors);
    TS_ASSIGN_OR_RETURN(m.descriptor_error, measurement_error(sets));
  }
  return m;
}

}  // namespace

Result<Model> train_model(std::vector<TrainingShape> shapes, const FeatureOptions& features, const ModelOptions& options,
                          std::vector<Eigen::MatrixXd>* metrics_out) {
  TS_ASSIGN_OR_RETURN(Model m, prepare_model(std::move(shapes), features, options));
  TS_ASSIGN_OR_RETURN(std::vector<Eigen::MatrixXd> metrics, training_metrics(m, options.threads));
  TS_RETURN_IF_ERROR(finish_training(m, metrics));
  if (metrics_out != nullptr) *metrics_out = std::move(metrics);
  return m;
}

namespace {

/// The shapes with `metric`'s feature options, metric set, measurement error, weights and label
/// metric; nothing computed between them yet. `what` names the caller in errors.
Result<Model> shapes_under_metric(std::vector<TrainingShape> shapes, const Model& metric, unsigned threads, const char* what) {
  Result<Model> prepared = prepare_model(std::move(shapes), metric.features,
                                         {.metrics = metric.metric_set, .threads = threads, .outline = metric.outline_metrics}, &metric.descriptor_error);
  if (!prepared.ok()) return prepared.status().with_context(what);
  Model m = std::move(*prepared);
  if (m.metric_names != metric.metric_names) return Status(ErrorCode::kInvalidArgument, std::string(what) + ": the metric's names are not the shapes'");
  m.weights = metric.weights;
  m.label_metric = metric.label_metric;
  return m;
}

}  // namespace

Result<Model> query_model(std::vector<TrainingShape> shapes, const Model& metric) {
  TS_ASSIGN_OR_RETURN(Model m, shapes_under_metric(std::move(shapes), metric, 1, "query_model"));
  // The metric's consistency, re-indexed by name (NaN for a pair it did not learn).
  const auto functions = static_cast<Eigen::Index>(m.function_names.size());
  m.function_consistency = Eigen::MatrixXd::Constant(functions, functions, std::numeric_limits<double>::quiet_NaN());
  std::vector<Eigen::Index> in_metric;
  for (const std::string& name : m.function_names) {
    const auto at = std::find(metric.function_names.begin(), metric.function_names.end(), name);
    in_metric.push_back(at == metric.function_names.end() ? -1 : static_cast<Eigen::Index>(at - metric.function_names.begin()));
  }
  const Eigen::Index learned = metric.function_consistency.rows();
  for (Eigen::Index a = 0; a < functions; ++a) {
    for (Eigen::Index b = 0; b < functions; ++b) {
      const Eigen::Index i = in_metric[static_cast<std::size_t>(a)], j = in_metric[static_cast<std::size_t>(b)];
      if (i >= 0 && j >= 0 && i < learned && j < learned && metric.function_consistency.cols() == learned) {
        m.function_consistency(a, b) = metric.function_consistency(i, j);
      }
    }
  }
  return m;
}

Result<Model> model_with_metric(std::vector<TrainingShape> shapes, const Model& metric, unsigned threads) {
  TS_ASSIGN_OR_RETURN(Model m, shapes_under_metric(std::move(shapes), metric, threads, "model_with_metric"));
  TS_ASSIGN_OR_RETURN(std::vector<Eigen::MatrixXd> metrics, training_metrics(m, threads));
  TS_ASSIGN_OR_RETURN(m.combined, combine_metrics(metrics, m.weights));
  m.function_consistency = function_consistency(m.combined, m.labels, static_cast<int>(m.function_names.size()));
  TS_RETURN_IF_ERROR(label_matrices(m, metrics));
  return m;
}

Result<Model> learn_from_sample(std::vector<TrainingShape> sample, const FeatureOptions& features, const ModelOptions& options,
                                std::size_t sigma_pairs, std::uint64_t seed) {
  TS_ASSIGN_OR_RETURN(Model m, prepare_model(std::move(sample), features, options));
  const auto n = static_cast<Eigen::Index>(m.size());
  // The pairs: every same-function pair of different styles (what consistency reads), then
  // uniform random pairs (what σ reads), each pair once.
  std::vector<std::pair<Eigen::Index, Eigen::Index>> pairs;
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = i + 1; j < n; ++j) {
      if (m.labels[static_cast<std::size_t>(i)].function == m.labels[static_cast<std::size_t>(j)].function) pairs.emplace_back(i, j);
    }
  }
  const std::size_t consistency_pairs = pairs.size();
  const auto all_pairs = static_cast<std::size_t>(n) * static_cast<std::size_t>(n - 1) / 2;
  std::vector<std::size_t> sigma_indices;  // into `pairs`
  if (sigma_pairs >= all_pairs) {
    for (Eigen::Index i = 0; i < n; ++i) {
      for (Eigen::Index j = i + 1; j < n; ++j) {
        if (m.labels[static_cast<std::size_t>(i)].function != m.labels[static_cast<std::size_t>(j)].function) pairs.emplace_back(i, j);
      }
    }
    for (std::size_t p = 0; p < pairs.size(); ++p) sigma_indices.push_back(p);
  } else {
    Rng rng(seed);
    std::set<std::pair<Eigen::Index, Eigen::Index>> drawn;
    while (drawn.size() < sigma_pairs) {
      auto i = static_cast<Eigen::Index>(rng.below(static_cast<std::uint64_t>(n)));
      auto j = static_cast<Eigen::Index>(rng.below(static_cast<std::uint64_t>(n)));
      if (i == j) continue;
      if (i > j) std::swap(i, j);
      if (!drawn.emplace(i, j).second) continue;
      const bool same = m.labels[static_cast<std::size_t>(i)].function == m.labels[static_cast<std::size_t>(j)].function;
      if (same) {
        const auto at = std::lower_bound(pairs.begin(), pairs.begin() + static_cast<std::ptrdiff_t>(consistency_pairs), std::make_pair(i, j));
        sigma_indices.push_back(static_cast<std::size_t>(at - pairs.begin()));
      } else {
        sigma_indices.push_back(pairs.size());
        pairs.emplace_back(i, j);
      }
    }
  }
  const std::size_t k = m.metric_names.size();
  Eigen::MatrixXd values(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(pairs.size()));
  TS_RETURN_IF_ERROR(parallel_for(pairs.size(), options.threads, [&](std::size_t p) -> Status {
    TS_ASSIGN_OR_RETURN(Eigen::VectorXd d, pair_metrics(m, m.shapes[static_cast<std::size_t>(pairs[p].first)],
                                                        m.shapes[static_cast<std::size_t>(pairs[p].second)]));
    values.col(static_cast<Eigen::Index>(p)) = d;
    return Status();
  }));
  if (!values.allFinite()) return Status(ErrorCode::kInvalidArgument, "learning: a non-finite distance between sampled shapes");
  // One n × n matrix at a time, holding the same-function entries (function_consistency reads
  // no other).
  const auto functions = static_cast<int>(m.function_names.size());
  Eigen::MatrixXd d(n, n);
  auto consistency_of = [&](const Eigen::RowVectorXd& row) {
    d.setZero();
    for (std::size_t p = 0; p < consistency_pairs; ++p) d(pairs[p].first, pairs[p].second) = d(pairs[p].second, pairs[p].first) = row(static_cast<Eigen::Index>(p));
    return function_consistency(d, m.labels, functions);
  };
  Eigen::VectorXd tcf(static_cast<Eigen::Index>(k)), sigma(static_cast<Eigen::Index>(k));
  for (std::size_t metric = 0; metric < k; ++metric) {
    const Eigen::RowVectorXd row = values.row(static_cast<Eigen::Index>(metric));
    std::vector<double> drawn;
    for (std::size_t p : sigma_indices) drawn.push_back(row(static_cast<Eigen::Index>(p)));
    const auto at = static_cast<Eigen::Index>(metric);
    sigma(at) = metric_scale(std::move(drawn));
    tcf(at) = sigma(at) > 0 ? total_consistency(consistency_of(row)) : std::numeric_limits<double>::quiet_NaN();
  }
  TS_ASSIGN_OR_RETURN(m.weights, weights_from_consistency(tcf, sigma, metric_families(m.metric_names)));
  m.function_consistency = consistency_of(m.weights.weight.transpose() * values);
  // The label metric from the sample's triples: a pair computed above is read from `values`,
  // another is computed (a sample of pairs draws fewer triples: 5000 per side).
  std::unordered_map<std::uint64_t, std::size_t> column;
  for (std::size_t p = 0; p < pairs.size(); ++p) column.emplace(static_cast<std::uint64_t>(pairs[p].first) << 32 | static_cast<std::uint64_t>(pairs[p].second), p);
  const PairMetrics pair = [&](int a, int b) -> Result<Eigen::VectorXd> {
    if (a > b) std::swap(a, b);
    const auto it = column.find(static_cast<std::uint64_t>(a) << 32 | static_cast<std::uint64_t>(b));
    if (it != column.end()) return Eigen::VectorXd(values.col(static_cast<Eigen::Index>(it->second)));
    return pair_metrics(m, m.shapes[static_cast<std::size_t>(a)], m.shapes[static_cast<std::size_t>(b)]);
  };
  LabelMetricOptions label_options;
  if (sigma_pairs < all_pairs) label_options.max_triples = 5000;
  TS_ASSIGN_OR_RETURN(m.label_metric, learn_label_metric(pair, k, m.labels, m.weights, label_options));
  m.paths.clear();
  m.labels.clear();
  m.shapes.clear();
  return m;
}

Result<std::vector<Eigen::MatrixXd>> training_metrics(const Model& m, unsigned threads) {
  const auto n = static_cast<Eigen::Index>(m.shapes.size());
  std::vector<Eigen::MatrixXd> metrics(m.metric_names.size(), Eigen::MatrixXd::Zero(n, n));
  std::vector<std::pair<Eigen::Index, Eigen::Index>> pairs;
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = i + 1; j < n; ++j) pairs.emplace_back(i, j);
  }
  TS_RETURN_IF_ERROR(parallel_for(pairs.size(), threads, [&](std::size_t p) -> Status {
    const auto [i, j] = pairs[p];
    TS_ASSIGN_OR_RETURN(Eigen::VectorXd d, pair_metrics(m, m.shapes[static_cast<std::size_t>(i)], m.shapes[static_cast<std::size_t>(j)]));
    for (std::size_t k = 0; k < metrics.size(); ++k) metrics[k](i, j) = metrics[k](j, i) = d(static_cast<Eigen::Index>(k));
    return Status();
  }));
  return metrics;
}

Result<Eigen::VectorXd> metric_distances(const Model& model, const ShapeFeatures& a, const ShapeFeatures& b) {
  TS_RETURN_IF_ERROR(check_features(a, model.metric_set, model.features, "first shape"));
  TS_RETURN_IF_ERROR(check_features(b, model.metric_set, model.features, "second shape"));
  return pair_metrics(model, a, b);
}

Result<Eigen::MatrixXd> metric_distances(const Model& model, const ShapeFeatures& query) {
  TS_RETURN_IF_ERROR(check_features(query, model.metric_set, model.features, "query"));
  Eigen::MatrixXd out(static_cast<Eigen::Index>(model.metric_names.size()), static_cast<Eigen::Index>(model.size()));
  TS_RETURN_IF_ERROR(parallel_for(model.size(), model.features.threads, [&](std::size_t t) -> Status {
    TS_ASSIGN_OR_RETURN(Eigen::VectorXd d, pair_metrics(model, query, model.shapes[t]));
    out.col(static_cast<Eigen::Index>(t)) = d;
    return Status();
  }));
  return out;
}

Result<Eigen::VectorXd> combined_distances(const Model& model, const ShapeFeatures& query) {
  TS_ASSIGN_OR_RETURN(Eigen::MatrixXd per_metric, metric_distances(model, query));
  return Eigen::VectorXd(per_metric.transpose() * model.weights.weight);
}

Result<BatchDistances> batch_matrices(const Model& model, std::span<const ShapeFeatures> queries, unsigned threads) {
  const auto n = static_cast<Eigen::Index>(model.size()), q = static_cast<Eigen::Index>(queries.size());
  for (std::size_t i = 0; i < queries.size(); ++i) {
    TS_RETURN_IF_ERROR(check_features(queries[i], model.metric_set, model.features, "query " + std::to_string(i)));
  }
  const bool learned_function = model.label_metric.function.learned, learned_style = model.label_metric.style.learned;
  BatchDistances out;
  auto block = [&](const Eigen::MatrixXd& training) {
    Eigen::MatrixXd d = Eigen::MatrixXd::Zero(n + q, n + q);
    d.topLeftCorner(n, n) = training;
    return d;
  };
  out.combined = block(model.combined);
  if (learned_function) out.function = block(model.function_combined);
  if (learned_style) out.style = block(model.style_combined);
  // Every pair with a query in it: (query a, shape b) for b < a in the combined order.
  std::vector<std::pair<Eigen::Index, Eigen::Index>> pairs;
  for (Eigen::Index a = n; a < n + q; ++a) {
    for (Eigen::Index b = 0; b < a; ++b) pairs.emplace_back(a, b);
  }
  auto features_of = [&](Eigen::Index i) -> const ShapeFeatures& {
    return i < n ? model.shapes[static_cast<std::size_t>(i)] : queries[static_cast<std::size_t>(i - n)];
  };
  TS_RETURN_IF_ERROR(parallel_for(pairs.size(), threads, [&](std::size_t p) -> Status {
    const auto [a, b] = pairs[p];
    TS_ASSIGN_OR_RETURN(Eigen::VectorXd per_metric, pair_metrics(model, features_of(a), features_of(b)));
    out.combined(a, b) = out.combined(b, a) = per_metric.dot(model.weights.weight);
    if (learned_function) out.function(a, b) = out.function(b, a) = per_metric.dot(model.label_metric.function.weight);
    if (learned_style) out.style(a, b) = out.style(b, a) = per_metric.dot(model.label_metric.style.weight);
    return Status();
  }));
  return out;
}

Result<Classification> classify(const Model& model, const ShapeFeatures& query) {
  TS_ASSIGN_OR_RETURN(Eigen::MatrixXd per_metric, metric_distances(model, query));
  Classification c;
  c.distances = per_metric.transpose() * model.weights.weight;
  if (c.distances.size() > 0) {
    Eigen::Index nearest = 0;
    c.distances.minCoeff(&nearest);
    c.nearest = static_cast<int>(nearest);
    c.nearest_contributions = per_metric.col(nearest).cwiseProduct(model.weights.weight);
  }
  c.function_distances = model.label_metric.function.learned ? Eigen::VectorXd(per_metric.transpose() * model.label_metric.function.weight)
                                                             : c.distances;
  c.style_distances = model.label_metric.style.learned ? Eigen::VectorXd(per_metric.transpose() * model.label_metric.style.weight) : c.distances;
  TS_ASSIGN_OR_RETURN(c.likelihoods, label_likelihoods(c.function_distances, c.style_distances, model.labels,
                                                       static_cast<int>(model.style_names.size()), static_cast<int>(model.function_names.size())));
  c.style = most_likely(c.likelihoods.style, c.likelihoods.style_determined);
  c.function = most_likely(c.likelihoods.function, c.likelihoods.function_determined);
  if (c.style < 0 || c.function < 0) return Status(ErrorCode::kInvalidArgument, "classify: the model has no labelled shapes");
  return c;
}

void write_consistency_weights(ByteWriter& w, const ConsistencyWeights& weights) {
  w.u32(weights.consistency_defined);
  w.vector(weights.tcf.unaryExpr([](double v) { return std::isnan(v) ? -1.0 : v; }).eval());  // −1: undefined (a TCF is ≥ 0)
  w.vector(weights.sigma);
  w.vector(weights.weight);
}

void write_label_metric(ByteWriter& w, const LabelMetric& metric, std::array<const Eigen::MatrixXd*, 2> training) {
  const std::array<const SideMetric*, 2> sides = {&metric.function, &metric.style};
  // Bits 0 and 1: the function and style sides are learned; bits 2 and 3: carried (SideMetric::carried).
  w.u32((metric.function.learned ? 1u : 0u) | (metric.style.learned ? 2u : 0u) | (metric.function.learned && metric.function.carried ? 4u : 0u) |
        (metric.style.learned && metric.style.carried ? 8u : 0u));
  for (std::size_t i = 0; i < sides.size(); ++i) {
    if (!sides[i]->learned) continue;
    w.vector(sides[i]->weight);
    w.f64(sides[i]->rate), w.f64(sides[i]->fallback_rate);
    w.u64(sides[i]->triples);
    w.u64(sides[i]->references);
    if (training[i] != nullptr) w.matrix(*training[i]);
  }
}

Status read_label_metric(ByteReader& r, std::size_t metrics, std::size_t shapes, LabelMetric& metric, std::array<Eigen::MatrixXd*, 2> training,
                         bool carried_flags) {
  TS_ASSIGN_OR_RETURN(const std::uint32_t flags, r.u32("label metric sides"));
  const std::uint32_t learned = flags & 3u, carried = flags >> 2;
  if (flags > (carried_flags ? 15u : 3u)) return Status(ErrorCode::kParseError, "label metric: unknown sides");
  if ((carried & ~learned) != 0) return Status(ErrorCode::kParseError, "label metric: a side carried but not learned");
  const std::array<SideMetric*, 2> sides = {&metric.function, &metric.style};
  const char* names[2] = {"function metric", "style metric"};
  for (std::size_t i = 0; i < sides.size(); ++i) {
    if ((learned & (1u << i)) == 0) continue;
    SideMetric& side = *sides[i];
    TS_ASSIGN_OR_RETURN(side.weight, r.vector(names[i], metrics));
    if (static_cast<std::size_t>(side.weight.size()) != metrics || !side.weight.allFinite() || (side.weight.array() < 0).any()) {
      return Status(ErrorCode::kParseError, std::string(names[i]) + ": not one finite, non-negative weight per metric");
    }
    TS_ASSIGN_OR_RETURN(side.rate, r.f64("rate"));
    TS_ASSIGN_OR_RETURN(side.fallback_rate, r.f64("fallback rate"));
    TS_ASSIGN_OR_RETURN(const std::uint64_t triples, r.u64("triples"));
    side.triples = static_cast<std::size_t>(triples);
    TS_ASSIGN_OR_RETURN(const std::uint64_t references, r.u64("reference groups"));
    side.references = static_cast<std::size_t>(references);
    side.learned = true;
    side.carried = (carried & (1u << i)) != 0;
    if (training[i] == nullptr) continue;
    TS_ASSIGN_OR_RETURN(*training[i], r.matrix(names[i], shapes * shapes));
    if (static_cast<std::size_t>(training[i]->rows()) != shapes || static_cast<std::size_t>(training[i]->cols()) != shapes ||
        !training[i]->allFinite()) {
      return Status(ErrorCode::kParseError, std::string(names[i]) + ": its training distances do not match " + std::to_string(shapes) + " shapes");
    }
  }
  return Status();
}

void write_metric_header(ByteWriter& w, const Model& m) {
  w.u32(static_cast<std::uint32_t>(m.metric_set));
  w.u32(static_cast<std::uint32_t>(m.outline_metrics));
  w.strings(m.style_names);
  w.strings(m.function_names);
}

Status read_metric_header(ByteReader& r, std::uint32_t version, const std::string& what, Model& m) {
  TS_ASSIGN_OR_RETURN(std::uint32_t set, r.u32("metric set"));
  if (set > static_cast<std::uint32_t>(MetricSet::kSpectral)) return Status(ErrorCode::kParseError, what + ": unknown metric set");
  m.metric_set = static_cast<MetricSet>(set);
  TS_ASSIGN_OR_RETURN(m.outline_metrics, read_outline_metrics(r, version));
  m.metric_names = metric_names(m.metric_set, m.features, m.outline_metrics);
  TS_ASSIGN_OR_RETURN(m.style_names, r.strings("style names", 4096));
  TS_ASSIGN_OR_RETURN(m.function_names, r.strings("function names", 4096));
  return Status();
}

Result<OutlineMetrics> read_outline_metrics(ByteReader& r, std::uint32_t version) {
  if (version < 2) return OutlineMetrics::kUnitHeight;
  TS_ASSIGN_OR_RETURN(std::uint32_t outline, r.u32("outline metrics"));
  if (outline > static_cast<std::uint32_t>(OutlineMetrics::kHeightAndWidth)) return Status(ErrorCode::kParseError, "unknown outline metrics");
  return static_cast<OutlineMetrics>(outline);
}

Result<ConsistencyWeights> read_consistency_weights(ByteReader& r, std::size_t metrics) {
  ConsistencyWeights out;
  TS_ASSIGN_OR_RETURN(out.consistency_defined, r.flag("consistency flag"));
  TS_ASSIGN_OR_RETURN(out.tcf, r.vector("TCF", metrics));
  TS_ASSIGN_OR_RETURN(out.sigma, r.vector("sigma", metrics));
  TS_ASSIGN_OR_RETURN(out.weight, r.vector("weights", metrics));
  const auto k = static_cast<Eigen::Index>(metrics);
  if (out.tcf.size() != k || out.sigma.size() != k || out.weight.size() != k) {
    return Status(ErrorCode::kParseError, "consistency weights: not one TCF, σ and weight per metric (" + std::to_string(metrics) + ")");
  }
  out.tcf = out.tcf.unaryExpr([](double v) { return v < 0 ? std::numeric_limits<double>::quiet_NaN() : v; });
  return out;
}

std::vector<std::uint8_t> serialize(const Model& m) {
  ByteWriter w;
  write_format_header(w, Model::kFormat, m.features);
  write_metric_header(w, m);
  w.u32(static_cast<std::uint32_t>(m.size()));
  for (std::size_t i = 0; i < m.size(); ++i) {
    w.string(m.paths[i]);
    w.i32(m.labels[i].style), w.i32(m.labels[i].function);
    write_shape_features(w, m.shapes[i]);
  }
  w.matrix(m.descriptor_error);
  write_consistency_weights(w, m.weights);
  w.matrix(m.combined);
  write_label_metric(w, m.label_metric, {&m.function_combined, &m.style_combined});
  w.crc();
  return w.take();
}

Result<Model> deserialize_model(std::span<const std::uint8_t> bytes, const Limits& limits) {
  TS_RETURN_IF_ERROR(check_limit("model size", bytes.size(), limits.max_input_bytes));
  ByteReader r(bytes, "model");
  Model m;
  TS_ASSIGN_OR_RETURN(std::uint32_t version, read_format_header(r, Model::kFormat, m.features));
  const FeatureOptions& f = m.features;
  TS_RETURN_IF_ERROR(read_metric_header(r, version, "model", m));
  TS_ASSIGN_OR_RETURN(std::uint32_t n, r.u32("shape count"));
  if (n > r.remaining() / 32) return Status(ErrorCode::kParseError, "model: shape count exceeds the file");
  for (std::uint32_t i = 0; i < n; ++i) {
    TS_ASSIGN_OR_RETURN(std::string path, r.string("path", 4096));
    ShapeLabel l;
    TS_ASSIGN_OR_RETURN(l.style, r.i32("style id"));
    TS_ASSIGN_OR_RETURN(l.function, r.i32("function id"));
    if (l.style < 0 || l.function < 0 || l.style >= static_cast<int>(m.style_names.size()) ||
        l.function >= static_cast<int>(m.function_names.size())) {
      return Status(ErrorCode::kParseError, "model: shape " + std::to_string(i) + " has a label outside the label space");
    }
    auto features = read_shape_features(r, f);
    if (!features.ok()) return features.status().with_context("model shape " + std::to_string(i));
    TS_RETURN_IF_ERROR(check_features(*features, m.metric_set, f, "model shape " + std::to_string(i)));
    m.paths.push_back(std::move(path));
    m.labels.push_back(l);
    m.shapes.push_back(std::move(*features));
  }
  const std::size_t metrics = m.metric_names.size();
  TS_ASSIGN_OR_RETURN(m.descriptor_error, r.matrix("measurement error", kDescriptorCount * 4096));
  TS_ASSIGN_OR_RETURN(m.weights, read_consistency_weights(r, metrics));
  TS_ASSIGN_OR_RETURN(m.combined, r.matrix("D_f", static_cast<std::size_t>(n) * n));
  if (m.combined.rows() != n || m.combined.cols() != n) {
    return Status(ErrorCode::kParseError, "model: D_f does not match " + std::to_string(n) + " shapes");
  }
  m.label_metric = fallback_label_metric(m.weights);
  m.function_combined = m.style_combined = m.combined;
  if (version >= 5) {
    TS_RETURN_IF_ERROR(read_label_metric(r, metrics, n, m.label_metric, {&m.function_combined, &m.style_combined}, version >= 6));
  }
  TS_RETURN_IF_ERROR(r.finish());
  if (uses_descriptors(m.metric_set) && (m.descriptor_error.rows() != kDescriptorCount || m.descriptor_error.cols() != f.descriptor_bins)) {
    return Status(ErrorCode::kParseError, "model: measurement error of the wrong shape");
  }
  m.function_consistency = function_consistency(m.combined, m.labels, static_cast<int>(m.function_names.size()));
  return m;
}

}  // namespace turnstyle
