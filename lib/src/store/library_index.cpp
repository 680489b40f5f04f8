#include "turnstyle/store/library_index.h"

#include <algorithm>
#include <cmath>
#include <future>
#include <numeric>
#include <queue>

#include "turnstyle/base/checksum.h"
#include "turnstyle/base/random.h"

namespace turnstyle {
namespace {

/// A model blob's fingerprint: the CRC-32C of its bytes before its own CRC trailer (the CRC of
/// a message followed by its CRC is the same constant for every message).
std::uint32_t model_fingerprint(std::span<const std::uint8_t> bytes) { return crc32c(bytes.first(bytes.size() < 4 ? 0 : bytes.size() - 4)); }

/// The fingerprint of the model blob the store keeps for `model`'s metric set and options (0
/// for none): what an index records it was built under.
Result<std::uint32_t> kept_model_crc(const LibraryStore& store, const LibraryModel& model) {
  TS_ASSIGN_OR_RETURN(std::optional<std::vector<std::uint8_t>> bytes,
                      store.get_blob(library_model_name(model.metric.metric_set, model.metric.features)));
  return bytes ? model_fingerprint(*bytes) : std::uint32_t{0};
}

constexpr std::size_t kEncodeBatch = 1024;   ///< embeddings projected per product when building
constexpr std::size_t kListSample = 64;      ///< codes per list the k-means sees
constexpr std::size_t kAssignBlock = 16384;  ///< codes filed per product

constexpr MetricSet kMetricSets[] = {MetricSet::kOutline, MetricSet::kDescriptors, MetricSet::kAll, MetricSet::kSpectral};

/// The projected (unquantized) signature of `features`.
Result<Eigen::VectorXf> project(const SignatureSpace& space, const Model& metric, const ShapeFeatures& features) {
  TS_ASSIGN_OR_RETURN(Eigen::VectorXd e, signature_embedding(metric, features));
  if (e.size() != space.mean.size()) {
    return Status(ErrorCode::kInvalidArgument, "signature index: an embedding of " + std::to_string(e.size()) + " values, the index has " +
                                                   std::to_string(space.mean.size()));
  }
  return (space.projection * (e - space.mean).cast<float>()).eval();
}

}  // namespace

std::string library_index_name(MetricSet metrics, const FeatureOptions& features) {
  return std::string("index ") + metric_set_name(metrics) + " " + feature_options_key(features);
}

Result<LibraryIndexSummary> build_library_index(LibraryStore& store, const LibraryModel& model, const SignatureOptions& options) {
  const Model& metric = model.metric;
  const std::string key = feature_options_key(metric.features);
  std::vector<std::int64_t> ids;
  TS_RETURN_IF_ERROR(store.scan({.options = key, .labelled = true, .features = false}, [&](LibraryShape&& s) {
    ids.push_back(s.id);
    return Status();
  }));
  if (ids.size() < 2) {
    return Status(ErrorCode::kInvalidArgument, "library index: needs two labelled shapes computed with " + key + " (" + std::to_string(ids.size()) + " found)");
  }
  // Pass 1: the principal directions from a seeded sample.
  std::vector<std::int64_t> sample = ids;
  if (sample.size() > options.sample) {
    Rng rng(options.seed);
    for (std::size_t i = 0; i < options.sample; ++i) std::swap(sample[i], sample[i + static_cast<std::size_t>(rng.below(sample.size() - i))]);
    sample.resize(options.sample);
  }
  std::vector<Eigen::VectorXd> embeddings;
  TS_RETURN_IF_ERROR(store.scan({.ids = sample, .threads = 0}, [&](LibraryShape&& s) -> Status {
    auto e = signature_embedding(metric, s.features);
    if (!e.ok()) return e.status().with_context("library shape " + std::to_string(s.id) + " (" + s.source + ")");
    embeddings.push_back(std::move(*e));
    return Status();
  }));
  if (embeddings.size() < 2) return Status(ErrorCode::kIoError, "library index: shapes were removed while building");
  Eigen::MatrixXd rows(static_cast<Eigen::Index>(embeddings.size()), embeddings.front().size());
  for (std::size_t i = 0; i < embeddings.size(); ++i) rows.row(static_cast<Eigen::Index>(i)) = embeddings[i].transpose();
  embeddings.clear();
  TS_ASSIGN_OR_RETURN(SignatureSpace space, principal_space(rows, options));
  rows.resize(0, 0);
  space.metric_set = metric.metric_set;
  space.features = metric.features;
  TS_ASSIGN_OR_RETURN(space.metric_crc, kept_model_crc(store, model));
  if (space.metric_crc != model_fingerprint(serialize(model))) {
    return Status(ErrorCode::kInvalidArgument, "library index: the model is not the one the library keeps (save_library_model first)");
  }
  // Pass 2: every shape encoded — a batch on a helper thread while the scan reads the next —
  // then the lists fitted to a sample of the codes and each shape filed.
  std::vector<IndexEntry> entries;
  entries.reserve(ids.size());
  Eigen::MatrixXd filling(static_cast<Eigen::Index>(kEncodeBatch), space.mean.size()), encoding(filling.rows(), filling.cols());
  Eigen::Index filled = 0;
  std::future<std::vector<SignatureCode>> pending;
  std::size_t pending_first = 0;
  auto collect = [&] {
    if (!pending.valid()) return;
    std::vector<SignatureCode> codes = pending.get();
    for (std::size_t r = 0; r < codes.size(); ++r) entries[pending_first + r].code = std::move(codes[r]);
  };
  auto hand_over = [&] {
    collect();
    std::swap(filling, encoding);
    const Eigen::Index rows = filled;
    pending_first = entries.size() - static_cast<std::size_t>(rows);
    filled = 0;
    pending = std::async(std::launch::async, [&space, &encoding, rows] { return encode_signatures(space, encoding.topRows(rows)); });
  };
  const Status scanned = store.scan({.options = key, .labelled = true, .threads = 0}, [&](LibraryShape&& s) -> Status {
    auto e = signature_embedding(metric, s.features);
    if (!e.ok()) return e.status().with_context("library shape " + std::to_string(s.id) + " (" + s.source + ")");
    if (e->size() != filling.cols()) return Status(ErrorCode::kInvalidArgument, "library index: shape " + std::to_string(s.id) + "'s embedding has another size");
    entries.push_back({s.id, 0, {}, {}, {}});
    filling.row(filled++) = e->transpose();
    if (filled == filling.rows()) hand_over();
    return Status();
  });
  if (scanned.ok() && filled > 0) hand_over();
  collect();  // always joined, also after a failed scan
  TS_RETURN_IF_ERROR(scanned);
  {
    const std::size_t lists = options.lists > 0 ? options.lists : static_cast<std::size_t>(std::ceil(std::sqrt(static_cast<double>(entries.size()))));
    std::vector<std::size_t> chosen(entries.size());
    std::iota(chosen.begin(), chosen.end(), std::size_t{0});
    Rng rng(options.seed + 1);
    const std::size_t take = std::min(entries.size(), lists * kListSample);
    for (std::size_t i = 0; i < take; ++i) std::swap(chosen[i], chosen[i + static_cast<std::size_t>(rng.below(chosen.size() - i))]);
    chosen.resize(take);
    std::sort(chosen.begin(), chosen.end());
    std::vector<SignatureCode> codes;
    codes.reserve(take);
    for (std::size_t i : chosen) codes.push_back(entries[i].code);
    TS_RETURN_IF_ERROR(fit_lists(space, codes, lists, options));
    space.indexed = entries.size();
  }
  for (std::size_t first = 0; first < entries.size(); first += kAssignBlock) {
    const std::size_t rows = std::min(kAssignBlock, entries.size() - first);
    Eigen::MatrixXf points(static_cast<Eigen::Index>(rows), space.dimensions());
    for (std::size_t i = 0; i < rows; ++i) points.row(static_cast<Eigen::Index>(i)) = decode_signature(space, entries[first + i].code).transpose();
    const std::vector<std::int32_t> lists = nearest_lists(space, points);
    for (std::size_t i = 0; i < rows; ++i) entries[first + i].list = lists[i];
  }
  const std::string name = library_index_name(metric.metric_set, metric.features);
  TS_RETURN_IF_ERROR(store.put_index(name, serialize(space), entries));
  return LibraryIndexSummary{entries.size(), space.lists(), std::min(ids.size(), options.sample), space.dimensions()};
}

Result<std::optional<LibraryIndex>> load_library_index(const LibraryStore& store, const LibraryModel& model, bool* stale) {
  if (stale != nullptr) *stale = false;
  const std::string name = library_index_name(model.metric.metric_set, model.metric.features);
  TS_ASSIGN_OR_RETURN(std::optional<std::vector<std::uint8_t>> bytes, store.get_blob(name));
  if (!bytes) return std::optional<LibraryIndex>();
  auto space = deserialize_signature_space(*bytes);
  if (!space.ok()) return space.status().with_context("library " + name);
  TS_ASSIGN_OR_RETURN(const std::uint32_t kept, kept_model_crc(store, model));
  if (space->metric_crc != kept) {
    if (stale != nullptr) *stale = true;
    return std::optional<LibraryIndex>();
  }
  return std::optional<LibraryIndex>(LibraryIndex{name, std::move(*space)});
}

Result<std::vector<IndexEntry>> index_candidates(const LibraryStore& store, const LibraryModel& model, const LibraryIndex& index,
                                                   const ShapeFeatures& query, std::span<const std::string> functions, std::size_t count,
                                                   std::size_t probes, LibrarySearch& search) {
  TS_ASSIGN_OR_RETURN(const Eigen::VectorXf q, project(index.space, model.metric, query));
  const std::vector<std::int32_t> lists = probe_lists(index.space, q, probes == 0 ? index.space.probes : probes);
  search.indexed = true;
  search.lists += lists.size();
  // The `count` nearest, as a max-heap on (distance, id), with their entries.
  std::priority_queue<std::pair<float, std::int64_t>> nearest;
  std::map<std::int64_t, IndexEntry> kept;
  TS_RETURN_IF_ERROR(store.scan_index(index.name, lists, [&](IndexEntry&& e) -> Status {
    ++search.entries;
    if (!functions.empty() && std::find(functions.begin(), functions.end(), e.function) == functions.end()) return Status();
    if (e.code.size() != static_cast<std::size_t>(index.space.dimensions())) {
      return Status(ErrorCode::kCorrupted, "library " + index.name + ": the entry of shape " + std::to_string(e.id) + " has " +
                                               std::to_string(e.code.size()) + " values, not " + std::to_string(index.space.dimensions()));
    }
    const std::pair<float, std::int64_t> item{signature_distance(index.space, q, e.code), e.id};
    e.query_distance = item.first;
    if (nearest.size() < count) {
      nearest.push(item);
      kept.emplace(e.id, std::move(e));
    } else if (count > 0 && item < nearest.top()) {
      kept.erase(nearest.top().second);
      nearest.pop();
      nearest.push(item);
      kept.emplace(e.id, std::move(e));
    }
    return Status();
  }));
  std::vector<IndexEntry> out;
  for (auto& [id, e] : kept) out.push_back(std::move(e));
  return out;
}

Result<std::vector<LibraryIndexReport>> describe_library_indexes(const LibraryStore& store, std::span<const std::string> option_keys) {
  std::vector<LibraryIndexReport> out;
  for (const std::string& key : option_keys) {
    for (MetricSet set : kMetricSets) {
      const std::string suffix = std::string(metric_set_name(set)) + " " + key;
      TS_ASSIGN_OR_RETURN(std::optional<std::vector<std::uint8_t>> bytes, store.get_blob("index " + suffix));
      if (!bytes) continue;
      auto space = deserialize_signature_space(*bytes);
      if (!space.ok()) return space.status().with_context("library index " + suffix);
      LibraryIndexReport r{"index " + suffix, 0, space->lists(), space->dimensions(), true};
      TS_ASSIGN_OR_RETURN(std::optional<std::vector<std::uint8_t>> model_bytes, store.get_blob("model " + suffix));
      if (model_bytes) r.stale = model_fingerprint(*model_bytes) != space->metric_crc;
      TS_RETURN_IF_ERROR(store.scan_index(r.name, {}, [&](IndexEntry&&) {
        ++r.entries;
        return Status();
      }));
      out.push_back(std::move(r));
    }
  }
  return out;
}

Status LibraryIndexer::annotate(LibraryShape& shape) {
  shape.index_entries.clear();
  if (shape.style.empty() || shape.function.empty()) return Status();
  const std::string key = feature_options_key(shape.options);
  auto it = by_options_.find(key);
  if (it == by_options_.end()) {
    std::vector<Loaded> loaded;
    for (MetricSet set : kMetricSets) {
      // A model or index this build cannot read (absent, another version, damaged) has no
      // index a query could use: the shape is stored without its entry, as by an older build.
      // Only a failing store stops the add.
      auto model = load_library_model(*store_, set, shape.options);
      if (!model.ok()) {
        if (model.status().code() == ErrorCode::kIoError) return model.status();
        continue;
      }
      auto index = load_library_index(*store_, *model);
      if (!index.ok()) {
        if (index.status().code() == ErrorCode::kIoError) return index.status();
        continue;
      }
      if (*index) loaded.push_back({(*index)->name, std::move(*model), std::move((*index)->space)});
    }
    it = by_options_.emplace(key, std::move(loaded)).first;
  }
  for (const Loaded& l : it->second) {
    auto embedding = signature_embedding(l.model.metric, shape.features);
    if (!embedding.ok()) return embedding.status().with_context("indexing " + shape.source);
    if (embedding->size() != l.space.mean.size()) return Status(ErrorCode::kInvalidArgument, "indexing " + shape.source + ": an embedding of the wrong size");
    IndexEntry e;
    e.code = encode_signature(l.space, *embedding);
    e.list = nearest_list(l.space, decode_signature(l.space, e.code));  // as build_library_index files them
    shape.index_entries.emplace_back(l.name, std::move(e));
  }
  return Status();
}

}  // namespace turnstyle
