#include "turnstyle/store/library_model.h"

#include <algorithm>
#include <cmath>
#include <future>
#include <limits>
#include <map>
#include <numeric>

#include "turnstyle/base/bytes.h"
#include "turnstyle/base/parallel.h"
#include "turnstyle/base/random.h"
#include "turnstyle/shape/feature_blob.h"
#include "turnstyle/store/library_index.h"

namespace turnstyle {
namespace {

constexpr std::size_t kCoverStyles = 8;       ///< sampled styles a function should reach first
constexpr std::size_t kMaxSigmaPairs = 20000;  ///< uniform pairs for σ

std::size_t sigma_pairs_of(std::size_t max_pairs) { return std::min(kMaxSigmaPairs, max_pairs / 4); }

int intern(std::vector<std::string>& names, std::map<std::string, int>& index, const std::string& name) {
  const auto [it, inserted] = index.emplace(name, static_cast<int>(names.size()));
  if (inserted) names.push_back(name);
  return it->second;
}

/// Calls `body(batch)` for every `size` consecutive shapes of a scan (the last batch shorter),
/// in order. Each body runs on a helper thread while the scan reads the next batch, so that
/// reading the store and computing overlap; at most two batches are held.
Status scan_in_batches(const LibraryStore& store, const LibraryFilter& filter, std::size_t size,
                       const std::function<Status(std::span<const LibraryShape>)>& body) {
  size = std::max<std::size_t>(size, 1);
  std::vector<LibraryShape> reading, working;
  std::future<Status> pending;
  auto finish_pending = [&]() -> Status { return pending.valid() ? pending.get() : Status(); };
  auto hand_over = [&]() -> Status {
    TS_RETURN_IF_ERROR(finish_pending());
    std::swap(reading, working);
    reading.clear();
    pending = std::async(std::launch::async, [&] { return body(working); });
    return Status();
  };
  reading.reserve(size);
  const Status scanned = store.scan(filter, [&](LibraryShape&& s) -> Status {
    reading.push_back(std::move(s));
    return reading.size() < size ? Status() : hand_over();
  });
  const Status last = finish_pending();  // always joined, also after a failed scan
  TS_RETURN_IF_ERROR(scanned);
  TS_RETURN_IF_ERROR(last);
  return reading.empty() ? Status() : body(reading);
}

/// D_f between `query` and each shape of a batch, on `threads` threads.
/// D_f, D_function and D_style from a query to each shape of a batch (batch × 3).
Result<Eigen::MatrixX3d> batch_distances(const Model& metric, const ShapeFeatures& query, std::span<const LibraryShape> batch, unsigned threads) {
  Eigen::MatrixX3d out(static_cast<Eigen::Index>(batch.size()), 3);
  const LabelMetric& label = metric.label_metric;
  TS_RETURN_IF_ERROR(parallel_for(batch.size(), threads, [&](std::size_t i) -> Status {
    auto d = metric_distances(metric, query, batch[i].features);
    if (!d.ok()) return d.status().with_context("library shape " + std::to_string(batch[i].id) + " (" + batch[i].source + ")");
    const auto row = static_cast<Eigen::Index>(i);
    out(row, 0) = d->dot(metric.weights.weight);
    out(row, 1) = label.function.learned ? d->dot(label.function.weight) : out(row, 0);
    out(row, 2) = label.style.learned ? d->dot(label.style.weight) : out(row, 0);
    return Status();
  }));
  return out;
}

/// The model's signature index a query may read: none when `options.exact`, when none was
/// built, or when it was built under an earlier model — `search.note` then says which.
Result<std::optional<LibraryIndex>> usable_index(const LibraryStore& store, const LibraryModel& model, const LibraryQueryOptions& options,
                                                 LibrarySearch& search) {
  if (options.exact) {
    search.note = "exact scan asked for";
    return std::optional<LibraryIndex>();
  }
  bool stale = false;
  TS_ASSIGN_OR_RETURN(std::optional<LibraryIndex> index, load_library_index(store, model, &stale));
  if (!index) {
    search.note = stale ? "the index was built under an earlier model (run turnstyle library learn)" : "no index (run turnstyle library learn)";
  }
  return index;
}

/// Which shapes a query compares: with the model's signature index (and not options.exact),
/// the candidates it finds go into `filter.ids`; otherwise the filter stays and the search
/// says why.
Result<LibrarySearch> search_plan(const LibraryStore& store, const LibraryModel& model, const ShapeFeatures& query,
                                  std::span<const std::string> functions, const LibraryQueryOptions& options, LibraryFilter& filter) {
  LibrarySearch search;
  TS_ASSIGN_OR_RETURN(std::optional<LibraryIndex> index, usable_index(store, model, options, search));
  if (!index) return search;
  TS_ASSIGN_OR_RETURN(std::vector<IndexEntry> found,
                      index_candidates(store, model, *index, query, functions, options.candidates, options.probes, search));
  if (found.empty()) {
    search.indexed = false;
    search.note = "the index found no candidate in the lists it read";
    return search;
  }
  std::vector<std::int64_t> ids;
  for (const IndexEntry& e : found) ids.push_back(e.id);
  filter.ids = std::move(ids);
  return search;
}

/// The styles a replacement ranks exactly: with the model's index (and not options.exact), the
/// styles of the options.neighbours shapes nearest to each patient shape among the library's
/// shapes of its function; empty (every style) otherwise, and the search says why.
Result<std::vector<std::string>> candidate_styles(const LibraryStore& store, const LibraryModel& model, std::span<const ShapeFeatures> patient,
                                                  std::span<const std::string> patient_functions, const LibraryQueryOptions& options,
                                                  LibrarySearch& search) {
  TS_ASSIGN_OR_RETURN(std::optional<LibraryIndex> index, usable_index(store, model, options, search));
  if (!index) return std::vector<std::string>();
  std::vector<std::string> styles;
  for (std::size_t q = 0; q < patient.size(); ++q) {
    TS_ASSIGN_OR_RETURN(std::vector<IndexEntry> found, index_candidates(store, model, *index, patient[q], patient_functions.subspan(q, 1),
                                                                         options.neighbours, options.probes, search));
    for (const IndexEntry& e : found) styles.push_back(e.style);
  }
  std::sort(styles.begin(), styles.end());
  styles.erase(std::unique(styles.begin(), styles.end()), styles.end());
  if (styles.empty()) {
    search.indexed = false;
    search.note = "the index found no candidate in the lists it read";
  }
  return styles;
}

}  // namespace

std::vector<std::size_t> sample_library(std::span<const std::pair<std::string, std::string>> labels, std::size_t max_pairs, std::uint64_t seed) {
  std::vector<std::string> style_names, function_names;
  std::map<std::string, int> style_index, function_index;
  std::vector<std::vector<int>> functions_of;  // per style
  for (const auto& [style, function] : labels) {
    const int s = intern(style_names, style_index, style);
    const int f = intern(function_names, function_index, function);
    if (functions_of.size() <= static_cast<std::size_t>(s)) functions_of.resize(static_cast<std::size_t>(s) + 1);
    functions_of[static_cast<std::size_t>(s)].push_back(f);
  }
  std::vector<std::size_t> order(style_names.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  Rng rng(seed);
  for (std::size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[static_cast<std::size_t>(rng.below(i))]);
  const std::size_t budget = max_pairs - sigma_pairs_of(max_pairs);
  std::vector<std::size_t> styles_with(function_names.size(), 0);  // sampled styles per function
  std::vector<bool> taken(style_names.size(), false);
  std::size_t pairs = 0;
  auto take_if = [&](std::size_t s, bool only_to_cover) {
    std::size_t added = 0;
    bool covers = false;
    for (int f : functions_of[s]) {
      added += styles_with[static_cast<std::size_t>(f)];
      covers = covers || styles_with[static_cast<std::size_t>(f)] < kCoverStyles;
    }
    if (taken[s] || (only_to_cover && !covers) || pairs + added > budget) return;
    taken[s] = true;
    pairs += added;
    for (int f : functions_of[s]) ++styles_with[static_cast<std::size_t>(f)];
  };
  for (std::size_t s : order) take_if(s, true);
  for (std::size_t s : order) take_if(s, false);
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < labels.size(); ++i) {
    if (taken[static_cast<std::size_t>(style_index.at(labels[i].first))]) out.push_back(i);
  }
  return out;
}

Result<LibraryModel> learn_library_model(const LibraryStore& store, const FeatureOptions& features, const LibraryLearningOptions& options) {
  const std::string key = feature_options_key(features);
  std::vector<std::int64_t> ids;
  std::vector<std::pair<std::string, std::string>> labels;
  TS_RETURN_IF_ERROR(store.scan({.options = key, .labelled = true, .features = false}, [&](const LibraryShape& s) {
    ids.push_back(s.id);
    labels.emplace_back(s.style, s.function);
    return Status();
  }));
  if (ids.size() < 2) {
    return Status(ErrorCode::kInvalidArgument, "library: learning needs two shapes with both labels computed with " + key + " (" +
                                                   std::to_string(ids.size()) + " found)");
  }
  LibraryModel out;
  out.learning.library_shapes = ids.size();
  const std::size_t all_pairs = ids.size() * (ids.size() - 1) / 2;
  std::vector<std::int64_t> chosen = ids;
  if (all_pairs > options.max_pairs) {
    chosen.clear();
    for (std::size_t i : sample_library(labels, options.max_pairs, options.seed)) chosen.push_back(ids[i]);
    out.learning.sampled = true;
  }
  std::vector<TrainingShape> sample;
  TS_RETURN_IF_ERROR(store.scan({.ids = chosen, .threads = 0}, [&](LibraryShape&& s) {
    sample.push_back({s.source, s.style, s.function, std::move(s.features)});
    return Status();
  }));
  if (sample.size() != chosen.size()) return Status(ErrorCode::kIoError, "library: shapes were removed while learning");
  out.learning.sample_shapes = sample.size();
  {
    std::vector<std::string> styles;
    for (const TrainingShape& s : sample) styles.push_back(s.style);
    std::sort(styles.begin(), styles.end());
    out.learning.sample_styles = static_cast<std::size_t>(std::unique(styles.begin(), styles.end()) - styles.begin());
  }
  if (!out.learning.sampled) {
    TS_ASSIGN_OR_RETURN(out.metric, train_model(std::move(sample), features, options.model));
    out.learning.pairs = all_pairs;
    out.metric.paths.clear();
    out.metric.labels.clear();
    out.metric.shapes.clear();
    out.metric.combined.resize(0, 0);
  } else {
    std::size_t same_function = 0;
    std::map<std::string, std::size_t> per_function;
    for (const TrainingShape& s : sample) same_function += per_function[s.function]++;
    const std::size_t sample_pairs = sample.size() * (sample.size() - 1) / 2;
    const std::size_t sigma = sigma_pairs_of(options.max_pairs);
    TS_ASSIGN_OR_RETURN(out.metric, learn_from_sample(std::move(sample), features, options.model, sigma, options.seed));
    out.learning.pairs = sigma >= sample_pairs ? sample_pairs : same_function + sigma;  // an upper bound when σ pairs repeat
  }
  return out;
}

std::string library_model_name(MetricSet metrics, const FeatureOptions& features) {
  return std::string("model ") + metric_set_name(metrics) + " " + feature_options_key(features);
}

Status save_library_model(LibraryStore& store, const LibraryModel& model) {
  return store.put_blob(library_model_name(model.metric.metric_set, model.metric.features), serialize(model));
}

Result<LibraryModel> load_library_model(const LibraryStore& store, MetricSet metrics, const FeatureOptions& features) {
  const std::string name = library_model_name(metrics, features);
  TS_ASSIGN_OR_RETURN(std::optional<std::vector<std::uint8_t>> bytes, store.get_blob(name));
  if (!bytes) {
    return Status(ErrorCode::kNotFound, std::string("library: nothing learned for descriptors '") + metric_set_name(metrics) + "' and " +
                                            feature_options_key(features) + " (run turnstyle library learn)");
  }
  auto model = deserialize_library_model(*bytes);
  if (!model.ok()) return model.status().with_context("library " + name);
  return model;
}

std::vector<std::uint8_t> serialize(const LibraryModel& lm) {
  const Model& m = lm.metric;
  auto undefined_as_negative = [](const Eigen::MatrixXd& x) { return x.unaryExpr([](double v) { return std::isnan(v) ? -1.0 : v; }).eval(); };
  ByteWriter w;
  write_format_header(w, LibraryModel::kFormat, m.features);
  write_metric_header(w, m);
  w.matrix(m.descriptor_error);
  write_consistency_weights(w, m.weights);
  w.matrix(undefined_as_negative(m.function_consistency));  // −1: undefined (a cs is ≥ 0)
  for (std::size_t v : {lm.learning.library_shapes, lm.learning.sample_shapes, lm.learning.sample_styles, lm.learning.pairs}) w.u64(v);
  w.u32(lm.learning.sampled);
  write_label_metric(w, m.label_metric, {nullptr, nullptr});
  w.crc();
  return w.take();
}

Result<LibraryModel> deserialize_library_model(std::span<const std::uint8_t> bytes) {
  ByteReader r(bytes, "library model");
  LibraryModel lm;
  Model& m = lm.metric;
  TS_ASSIGN_OR_RETURN(std::uint32_t version, read_format_header(r, LibraryModel::kFormat, m.features));
  TS_RETURN_IF_ERROR(read_metric_header(r, version, "library model", m));
  const std::size_t functions = m.function_names.size();
  TS_ASSIGN_OR_RETURN(m.descriptor_error, r.matrix("measurement error", kDescriptorCount * 4096));
  TS_ASSIGN_OR_RETURN(m.weights, read_consistency_weights(r, m.metric_names.size()));
  TS_ASSIGN_OR_RETURN(m.function_consistency, r.matrix("function consistency", functions * functions));
  for (std::size_t* v : {&lm.learning.library_shapes, &lm.learning.sample_shapes, &lm.learning.sample_styles, &lm.learning.pairs}) {
    TS_ASSIGN_OR_RETURN(std::uint64_t x, r.u64("learning count"));
    *v = static_cast<std::size_t>(x);
  }
  TS_ASSIGN_OR_RETURN(lm.learning.sampled, r.flag("sampled flag"));
  m.label_metric = fallback_label_metric(m.weights);
  if (version >= 5) TS_RETURN_IF_ERROR(read_label_metric(r, m.metric_names.size(), 0, m.label_metric, {nullptr, nullptr}));
  TS_RETURN_IF_ERROR(r.finish());
  if (m.function_consistency.rows() != static_cast<Eigen::Index>(functions) || m.function_consistency.cols() != static_cast<Eigen::Index>(functions)) {
    return Status(ErrorCode::kParseError, "library model: the function consistency is not " + std::to_string(functions) + " × " +
                                              std::to_string(functions));
  }
  m.function_consistency = m.function_consistency.unaryExpr([](double v) { return v < 0 ? std::numeric_limits<double>::quiet_NaN() : v; });
  return lm;
}

Result<LibraryClassification> classify_in_library(const LibraryStore& store, const LibraryModel& model, const ShapeFeatures& query,
                                                  const LibraryQueryOptions& options, std::span<const std::string> functions) {
  const Model& metric = model.metric;
  LibraryClassification out;
  std::map<std::string, int> style_index, function_index;
  std::vector<ShapeLabel> labels;
  std::vector<double> distances, function_distances, style_distances;
  std::vector<std::int64_t>& ids = out.ids;
  double nearest = std::numeric_limits<double>::infinity();
  LibraryFilter filter{.options = feature_options_key(metric.features),
                       .functions = std::vector<std::string>(functions.begin(), functions.end()),
                       .labelled = true,
                       .threads = options.threads};
  TS_ASSIGN_OR_RETURN(out.search, search_plan(store, model, query, functions, options, filter));
  TS_RETURN_IF_ERROR(scan_in_batches(store, filter, options.batch, [&](std::span<const LibraryShape> batch) -> Status {
    TS_ASSIGN_OR_RETURN(Eigen::MatrixX3d d, batch_distances(metric, query, batch, options.threads));
    for (std::size_t i = 0; i < batch.size(); ++i) {
      labels.push_back({intern(out.style_names, style_index, batch[i].style), intern(out.function_names, function_index, batch[i].function)});
      distances.push_back(d(static_cast<Eigen::Index>(i), 0));
      function_distances.push_back(d(static_cast<Eigen::Index>(i), 1));
      style_distances.push_back(d(static_cast<Eigen::Index>(i), 2));
      ids.push_back(batch[i].id);
      if (distances.back() < nearest) {
        nearest = distances.back();
        out.nearest_id = batch[i].id;
        out.nearest_source = batch[i].source;
      }
    }
    return Status();
  }));
  if (labels.empty()) {
    return Status(ErrorCode::kInvalidArgument, "library: no labelled shape computed with " + filter.options +
                                                   (functions.empty() ? std::string() : " among the functions asked for"));
  }
  out.search.candidates = labels.size();
  Classification& c = out.classification;
  c.distances = Eigen::Map<const Eigen::VectorXd>(distances.data(), static_cast<Eigen::Index>(distances.size()));
  c.nearest = static_cast<int>(std::find(ids.begin(), ids.end(), out.nearest_id) - ids.begin());
  c.function_distances = Eigen::Map<const Eigen::VectorXd>(function_distances.data(), static_cast<Eigen::Index>(function_distances.size()));
  c.style_distances = Eigen::Map<const Eigen::VectorXd>(style_distances.data(), static_cast<Eigen::Index>(style_distances.size()));
  TS_ASSIGN_OR_RETURN(c.likelihoods, label_likelihoods(c.function_distances, c.style_distances, labels,
                                                       static_cast<int>(out.style_names.size()), static_cast<int>(out.function_names.size())));
  c.style = most_likely(c.likelihoods.style, c.likelihoods.style_determined);
  c.function = most_likely(c.likelihoods.function, c.likelihoods.function_determined);
  return out;
}

Result<Model> library_as_model(const LibraryStore& store, const LibraryModel& model, std::size_t max_pairs, unsigned threads) {
  const std::string key = feature_options_key(model.metric.features);
  std::size_t n = 0;
  TS_RETURN_IF_ERROR(store.scan({.options = key, .labelled = true, .features = false}, [&](LibraryShape&&) {
    ++n;
    return Status();
  }));
  if (n > 1 && n * (n - 1) / 2 > max_pairs) {
    return Status(ErrorCode::kLimitExceeded, "library: " + std::to_string(n) + " labelled shapes have " + std::to_string(n * (n - 1) / 2) +
                                                 " pairs, more than the " + std::to_string(max_pairs) +
                                                 " a model holds (a larger bound, or classify / replace --library, which stream)");
  }
  TS_ASSIGN_OR_RETURN(std::vector<TrainingShape> shapes, training_shapes(store, model.metric.features));
  return model_with_metric(std::move(shapes), model.metric, threads);
}

namespace {

/// Function ids of a replacement query in `metric`'s numbering (its consistency matrix is
/// indexed by them): the missing function and each patient shape's.
struct PatientFunctions {
  int missing = kUnknownLabel;
  std::vector<int> patient;
};
Result<PatientFunctions> patient_function_ids(const Model& metric, std::size_t patient_shapes, std::span<const std::string> patient_functions,
                                              const std::string& missing) {
  if (patient_shapes != patient_functions.size() || patient_shapes == 0) {
    return Status(ErrorCode::kInvalidArgument, "replacement: one function per patient shape, and at least one shape");
  }
  PatientFunctions out;
  TS_ASSIGN_OR_RETURN(out.missing, metric.function_id(missing));
  if (out.missing < 0) return Status(ErrorCode::kInvalidArgument, "replacement: the missing function is required");
  for (const std::string& f : patient_functions) {
    TS_ASSIGN_OR_RETURN(int id, metric.function_id(f));
    if (id < 0) return Status(ErrorCode::kInvalidArgument, "replacement: every patient shape needs its function");
    if (id == out.missing) return Status(ErrorCode::kInvalidArgument, "replacement: the patient already has the missing function");
    out.patient.push_back(id);
  }
  return out;
}

}  // namespace

Result<std::vector<LibraryCandidate>> replace_from_model(const Model& model, std::span<const ShapeFeatures> patient,
                                                         std::span<const std::string> patient_functions, const std::string& missing,
                                                         ReplacementStrategy strategy) {
  TS_ASSIGN_OR_RETURN(PatientFunctions ids, patient_function_ids(model, patient.size(), patient_functions, missing));
  Eigen::MatrixXd to_library(static_cast<Eigen::Index>(patient.size()), static_cast<Eigen::Index>(model.size()));
  for (std::size_t i = 0; i < patient.size(); ++i) {
    TS_ASSIGN_OR_RETURN(Eigen::VectorXd row, combined_distances(model, patient[i]));
    to_library.row(static_cast<Eigen::Index>(i)) = row.transpose();
  }
  TS_ASSIGN_OR_RETURN(std::vector<ReplacementCandidate> ranked,
                      rank_replacements(to_library, ids.patient, model.labels, model.function_consistency, ids.missing, strategy));
  std::vector<LibraryCandidate> out;
  for (const ReplacementCandidate& c : ranked) {
    out.push_back({model.style_names[static_cast<std::size_t>(c.style)], 0, model.paths[static_cast<std::size_t>(c.library_index)], c.score});
  }
  return out;
}

Result<std::vector<LibraryCandidate>> replace_from_library(const LibraryStore& store, const LibraryModel& model,
                                                           std::span<const ShapeFeatures> patient,
                                                           std::span<const std::string> patient_functions, const std::string& missing,
                                                           ReplacementStrategy strategy, std::size_t top, const LibraryQueryOptions& options,
                                                           LibrarySearch* search) {
  const Model& metric = model.metric;
  TS_ASSIGN_OR_RETURN(PatientFunctions function_ids, patient_function_ids(metric, patient.size(), patient_functions, missing));
  const int missing_id = function_ids.missing;
  const std::vector<int>& functions = function_ids.patient;
  const std::string key = feature_options_key(metric.features);
  LibraryFilter filter{.options = key, .labelled = true, .threads = options.threads};
  filter.functions.assign(patient_functions.begin(), patient_functions.end());
  LibrarySearch searched;
  TS_ASSIGN_OR_RETURN(filter.styles, candidate_styles(store, model, patient, patient_functions, options, searched));
  // Patient shapes by function id, so that a library shape meets only the patient shapes of
  // its own function.
  std::map<int, std::vector<std::size_t>> patient_of;
  for (std::size_t q = 0; q < functions.size(); ++q) patient_of[functions[q]].push_back(q);
  std::vector<std::string> style_names;
  std::map<std::string, int> style_index;
  std::vector<ShapeLabel> labels;
  std::vector<std::int64_t> ids;
  std::vector<std::string> sources;  // of the donors, "" for the others
  std::vector<std::vector<double>> columns;  // per library shape: D_f to each patient shape (0 where unused)
  // The donors first: their labels and sources only (no distance to them is needed).
  TS_RETURN_IF_ERROR(store.scan({.options = key, .functions = {missing}, .styles = filter.styles, .labelled = true, .features = false},
                                [&](const LibraryShape& s) {
    labels.push_back({intern(style_names, style_index, s.style), missing_id});
    ids.push_back(s.id);
    sources.push_back(s.source);
    columns.emplace_back(patient.size(), 0.0);
    return Status();
  }));
  TS_RETURN_IF_ERROR(scan_in_batches(store, filter, options.batch, [&](std::span<const LibraryShape> batch) -> Status {
    // The (library shape, patient shape) pairs of one function in this batch.
    std::vector<std::pair<std::size_t, std::size_t>> work;
    std::vector<int> function_of(batch.size());
    for (std::size_t i = 0; i < batch.size(); ++i) {
      TS_ASSIGN_OR_RETURN(function_of[i], metric.function_id(batch[i].function));
      const auto it = patient_of.find(function_of[i]);
      if (it != patient_of.end()) {
        for (std::size_t q : it->second) work.emplace_back(i, q);
      }
    }
    std::vector<double> d(work.size());
    TS_RETURN_IF_ERROR(parallel_for(work.size(), options.threads, [&](std::size_t w) -> Status {
      const LibraryShape& s = batch[work[w].first];
      auto per_metric = metric_distances(metric, patient[work[w].second], s.features);
      if (!per_metric.ok()) return per_metric.status().with_context("library shape " + std::to_string(s.id) + " (" + s.source + ")");
      d[w] = per_metric->dot(metric.weights.weight);
      return Status();
    }));
    const std::size_t first = labels.size();
    for (std::size_t i = 0; i < batch.size(); ++i) {
      labels.push_back({intern(style_names, style_index, batch[i].style), function_of[i]});
      ids.push_back(batch[i].id);
      sources.emplace_back();  // not a donor
      columns.emplace_back(patient.size(), 0.0);
    }
    for (std::size_t w = 0; w < work.size(); ++w) columns[first + work[w].first][work[w].second] = d[w];
    return Status();
  }));
  Eigen::MatrixXd to_library(static_cast<Eigen::Index>(patient.size()), static_cast<Eigen::Index>(labels.size()));
  for (std::size_t t = 0; t < columns.size(); ++t) {
    for (std::size_t q = 0; q < patient.size(); ++q) to_library(static_cast<Eigen::Index>(q), static_cast<Eigen::Index>(t)) = columns[t][q];
  }
  TS_ASSIGN_OR_RETURN(std::vector<ReplacementCandidate> ranked,
                      rank_replacements(to_library, functions, labels, metric.function_consistency, missing_id, strategy));
  std::vector<LibraryCandidate> out;
  for (std::size_t i = 0; i < std::min(top, ranked.size()); ++i) {
    const auto t = static_cast<std::size_t>(ranked[i].library_index);
    out.push_back({style_names[static_cast<std::size_t>(ranked[i].style)], ids[t], sources[t], ranked[i].score});
  }
  searched.candidates = labels.size();
  if (search != nullptr) *search = std::move(searched);
  return out;
}

}  // namespace turnstyle
