// Learning from a shape library and querying it without holding it (issue 21): the consistency
// weights (TCF) and σ's of §7.3.1 from a bounded, label-stratified sample of pairs, kept in the
// store beside the shapes; classification (§7.2.1) and replacement (§7.3.2) queries that stream
// the store's shapes in batches, with memory bounded by a batch, not by the library. For a
// library whose pairs fit the bound the result is the model file's (train_model on the same
// shapes), and so are the labels and the candidates.
#pragma once
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "turnstyle/base/status.h"
#include "turnstyle/decide/model.h"
#include "turnstyle/store/library.h"

namespace turnstyle {

/// How much of a library learning reads.
struct LibraryLearningOptions {
  ModelOptions model;
  /// Bound on the shape pairs whose metrics are computed. A library with at most this many
  /// pairs is learned from every pair (exactly train_model); a larger one from a sample.
  std::size_t max_pairs = 100000;
  std::uint64_t seed = 1;  ///< of the sample
};

/// What was learned and from how much.
struct LibraryLearning {
  std::size_t library_shapes = 0;  ///< labelled shapes of the options at learning time
  std::size_t sample_shapes = 0, sample_styles = 0;
  std::size_t pairs = 0;  ///< pairs whose metrics were computed
  bool sampled = false;   ///< false: every pair (the model file's weights)
};

/// A library's learned metric: a Model without shapes (names, measurement error, weights,
/// function consistency of D_f) and how it was learned.
struct LibraryModel {
  static constexpr std::uint32_t kVersion = 5;  ///< as Model's: 2 outline metrics, 3 DescriptorSet 2, 4 ADF signature, 5 label metric
  static constexpr FormatVersions kFormat{"TSLM", "library model", kVersion, 3, 4};  ///< read_format_header's gate
  Model metric;
  LibraryLearning learning;
};

/// The sample, stratified by label: styles in a seeded random order, first each style that
/// brings a function still found in fewer than 8 sampled styles, then any style, every sampled
/// style with all its shapes, while the same-function pairs of different styles stay within
/// ¾ of `max_pairs`; the rest of the bound (at most 20 000) are uniform pairs for σ. `labels`
/// are (style, function) names per shape; returns the sampled shapes' indices, ascending.
std::vector<std::size_t> sample_library(std::span<const std::pair<std::string, std::string>> labels, std::size_t max_pairs, std::uint64_t seed);

/// Learns a library's metric from its labelled shapes computed with `features`
/// (LibraryLearningOptions says how many pairs). kInvalidArgument with fewer than two.
Result<LibraryModel> learn_library_model(const LibraryStore& store, const FeatureOptions& features, const LibraryLearningOptions& options = {});

/// The name a library model is kept under in its store: one per metric set and feature options.
std::string library_model_name(MetricSet metrics, const FeatureOptions& features);
/// Learns and keeps the model in the store (replacing the previous one of that name).
Status save_library_model(LibraryStore& store, const LibraryModel& model);
/// The model kept for these metrics and options; kNotFound when none was learned
/// (`turnstyle library learn`).
Result<LibraryModel> load_library_model(const LibraryStore& store, MetricSet metrics, const FeatureOptions& features);

/// The library's labelled shapes of the learned options held as a model with the learned
/// metric (model_with_metric): what needs D_f between every shape — sort, serve, the C API —
/// uses a library through it. A library learned from every pair and not grown since gives the
/// model file `train --library` writes. kLimitExceeded when its shapes have more than
/// `max_pairs` pairs (the metrics of every pair are computed and held).
Result<Model> library_as_model(const LibraryStore& store, const LibraryModel& model, std::size_t max_pairs, unsigned threads = 0);

std::vector<std::uint8_t> serialize(const LibraryModel& model);
Result<LibraryModel> deserialize_library_model(std::span<const std::uint8_t> bytes);

/// How a query streams: shapes per batch (memory is a batch of features) and threads.
struct LibraryQueryOptions {
  std::size_t batch = 32;  ///< small enough that a batch stays in cache between reading and computing
  unsigned threads = 0;  ///< 0 = hardware concurrency
  /// true: compare every shape even when the library has a signature index (library_index.h).
  bool exact = false;
  std::size_t candidates = 1024;  ///< with an index: shapes re-ranked with the exact D_f (1024: docs/benchmarks.md, issue 39 step 2)
  std::size_t probes = 0;        ///< with an index: lists read; 0 = the index's default
  std::size_t neighbours = 32;   ///< with an index, a replacement: per patient shape, the nearest shapes whose styles are ranked
};

/// How a query used the signature index (or why not), as the JSON outputs report it.
struct LibrarySearch {
  bool indexed = false;        ///< false: every shape of the options (and functions) compared
  std::size_t lists = 0;       ///< lists read
  std::size_t entries = 0;     ///< index entries read
  std::size_t candidates = 0;  ///< shapes whose exact D_f was computed
  std::string note;            ///< why not indexed ("exact scan asked for", "no index …"), or ""
};

/// classify (model.h) against the library's labelled shapes of the model's options: D_f to
/// each from the learned weights, then §7.2.1. With a signature index (and not
/// `options.exact`) against the `options.candidates` shapes nearest in signature space instead:
/// their exact D_f, then §7.2.1 over them (`search` says which). Label names are the library's, in id order of
/// first appearance. `functions` (the prefilter): when the query's function is known to be
/// one of these, only their shapes are read (through the store's function index) — the style
/// then comes from those function groups alone, and the function is one of them.
struct LibraryClassification {
  Classification classification;  ///< `nearest`: the index in id order of the labelled shapes
  std::vector<std::string> style_names, function_names;
  std::int64_t nearest_id = 0;
  std::string nearest_source;
  std::vector<std::int64_t> ids;  ///< the compared shapes, in the order of `classification.distances`
  LibrarySearch search;
};
Result<LibraryClassification> classify_in_library(const LibraryStore& store, const LibraryModel& model, const ShapeFeatures& query,
                                                  const LibraryQueryOptions& options = {}, std::span<const std::string> functions = {});

/// rank_replacements (style.h) against the library: only the shapes of the patient's functions
/// and of the missing one are read (the store's function index), and D_f is computed only
/// between a patient shape and the library shapes of its own function — the only entries the
/// ranking reads. With a signature index (and not `options.exact`) only the candidate styles'
/// shapes: the styles of each patient shape's `options.neighbours` nearest shapes of its
/// function in signature space. Candidates ascending by score, at most `top`; `search`, when
/// given, says how the shapes were chosen.
struct LibraryCandidate {
  std::string style;
  std::int64_t id = 0;  ///< the donor: the style's shape of the missing function
  std::string source;
  double score = 0.0;
};
/// The same ranking from a model that holds its shapes (a model file): D_f from every patient
/// shape to every model shape, then rank_replacements. Every ranked candidate (no `top`); the
/// ids are 0. Error for a function the model does not know.
Result<std::vector<LibraryCandidate>> replace_from_model(const Model& model, std::span<const ShapeFeatures> patient,
                                                         std::span<const std::string> patient_functions, const std::string& missing,
                                                         ReplacementStrategy strategy);
Result<std::vector<LibraryCandidate>> replace_from_library(const LibraryStore& store, const LibraryModel& model,
                                                           std::span<const ShapeFeatures> patient,
                                                           std::span<const std::string> patient_functions, const std::string& missing,
                                                           ReplacementStrategy strategy, std::size_t top,
                                                           const LibraryQueryOptions& options = {}, LibrarySearch* search = nullptr);

}  // namespace turnstyle
