#include "turnstyle/store/library.h"

#include <algorithm>
#include <set>

#include "turnstyle/shape/feature_blob.h"

namespace turnstyle {

Status check_library_shape(const LibraryShape& s) {
  if (s.source.empty()) return Status(ErrorCode::kInvalidArgument, "library shape: empty source");
  const bool hex = s.sha256.size() == 64 && std::all_of(s.sha256.begin(), s.sha256.end(), [](char c) {
                     return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f');
                   });
  if (!hex) return Status(ErrorCode::kInvalidArgument, "library shape " + s.source + ": sha256 is not 64 lowercase hex digits");
  for (const std::string* text : {&s.source, &s.style, &s.function}) {
    if (std::any_of(text->begin(), text->end(), [](char c) { return static_cast<unsigned char>(c) < 0x20; })) {
      return Status(ErrorCode::kInvalidArgument, "library shape " + s.source + ": control character in a source or label");
    }
  }
  return Status();
}

bool matches(const LibraryFilter& filter, const LibraryShape& shape) {
  if (!filter.options.empty() && feature_options_key(shape.options) != filter.options) return false;
  if (filter.labelled && (shape.style.empty() || shape.function.empty())) return false;
  if (!filter.functions.empty() && std::find(filter.functions.begin(), filter.functions.end(), shape.function) == filter.functions.end()) {
    return false;
  }
  if (!filter.styles.empty() && std::find(filter.styles.begin(), filter.styles.end(), shape.style) == filter.styles.end()) return false;
  return !filter.ids || std::find(filter.ids->begin(), filter.ids->end(), shape.id) != filter.ids->end();
}

Result<LibrarySummary> summarize(const LibraryStore& store) {
  LibrarySummary out;
  TS_RETURN_IF_ERROR(store.scan({.features = false}, [&](const LibraryShape& s) {  // labels only: no blob read
    ++out.shapes;
    ++out.by_style[s.style];
    ++out.by_function[s.function];
    ++out.by_options[s.options_key];
    return Status();
  }));
  return out;
}

Result<std::vector<TrainingShape>> training_shapes(const LibraryStore& store, const FeatureOptions& options) {
  const std::string key = feature_options_key(options);
  std::vector<TrainingShape> out;
  TS_RETURN_IF_ERROR(store.scan({.options = key, .labelled = true}, [&](LibraryShape&& s) {
    out.push_back({s.source, s.style, s.function, std::move(s.features)});
    return Status();
  }));
  if (out.empty()) {
    return Status(ErrorCode::kInvalidArgument, "library: no shape with both labels computed with " + key);
  }
  return out;
}

Result<LibraryMergeCounts> merge_library(const LibraryStore& from, LibraryStore& into, std::size_t batch,
                                         const std::function<Status(LibraryShape&)>& prepare) {
  if (&from == &into) return Status(ErrorCode::kInvalidArgument, "library merge: a library into itself");
  if (batch == 0) return Status(ErrorCode::kInvalidArgument, "library merge: a batch of 0 shapes");
  LibraryMergeCounts counts;
  std::vector<LibraryShape> pending;
  auto flush = [&]() -> Status {
    if (pending.empty()) return Status();
    TS_ASSIGN_OR_RETURN(std::vector<std::int64_t> ids, into.add_all(pending));
    counts.added += ids.size();
    pending.clear();
    return Status();
  };
  TS_RETURN_IF_ERROR(from.scan({}, [&](LibraryShape&& shape) -> Status {
    TS_ASSIGN_OR_RETURN(std::int64_t existing, into.find(shape.sha256, shape.options));
    if (existing != 0) {
      ++counts.skipped;
      return Status();
    }
    shape.id = 0;
    if (prepare) TS_RETURN_IF_ERROR(prepare(shape));
    pending.push_back(std::move(shape));
    return pending.size() < batch ? Status() : flush();
  }));
  TS_RETURN_IF_ERROR(flush());
  return counts;
}

Result<std::int64_t> MemoryLibrary::find(const std::string& sha256, const FeatureOptions& options) const {
  const std::string key = feature_options_key(options);
  for (const LibraryShape& s : shapes_) {
    if (s.sha256 == sha256 && feature_options_key(s.options) == key) return s.id;
  }
  return std::int64_t{0};
}

Result<std::int64_t> MemoryLibrary::add(const LibraryShape& shape) {
  TS_ASSIGN_OR_RETURN(std::vector<std::int64_t> ids, add_all(std::span<const LibraryShape>(&shape, 1)));
  return ids.front();
}

Result<std::vector<std::int64_t>> MemoryLibrary::add_all(std::span<const LibraryShape> shapes) {
  std::set<std::pair<std::string, std::string>> batch;  // (sha256, options) within this call
  for (const LibraryShape& shape : shapes) {
    TS_RETURN_IF_ERROR(check_library_shape(shape));
    TS_ASSIGN_OR_RETURN(std::int64_t existing, find(shape.sha256, shape.options));
    if (existing != 0 || !batch.emplace(shape.sha256, feature_options_key(shape.options)).second) {
      return Status(ErrorCode::kInvalidArgument, "library: " + shape.source + " is stored already (same input and feature options)");
    }
  }
  std::vector<std::int64_t> ids;
  for (const LibraryShape& shape : shapes) {
    shapes_.push_back(shape);
    LibraryShape& stored = shapes_.back();
    stored.id = next_id_++;
    for (auto& [index, entry] : stored.index_entries) {
      IndexEntry e = entry;
      e.id = stored.id;
      e.style = stored.style;
      e.function = stored.function;
      indexes_[index][{e.list, e.id}] = std::move(e);
    }
    stored.index_entries.clear();
    ids.push_back(stored.id);
  }
  return ids;
}

Result<std::size_t> MemoryLibrary::remove_source(const std::string& source) {
  const auto before = shapes_.size();
  std::set<std::int64_t> removed;
  for (const LibraryShape& s : shapes_) {
    if (s.source == source) removed.insert(s.id);
  }
  std::erase_if(shapes_, [&](const LibraryShape& s) { return s.source == source; });
  for (auto& [name, entries] : indexes_) std::erase_if(entries, [&](const auto& e) { return removed.count(e.first.second) > 0; });
  return before - shapes_.size();
}

Status MemoryLibrary::scan(const LibraryFilter& filter, const std::function<Status(LibraryShape&&)>& visit) const {
  for (const LibraryShape& s : shapes_) {
    if (!matches(filter, s)) continue;
    const std::string key = feature_options_key(s.options);
    if (filter.features) {
      LibraryShape copy = s;
      copy.options_key = key;
      TS_RETURN_IF_ERROR(visit(std::move(copy)));
    } else {
      TS_RETURN_IF_ERROR(visit(LibraryShape{s.id, s.source, s.sha256, s.style, s.function, {}, {}, key}));
    }
  }
  return Status();
}

Status MemoryLibrary::put_blob(const std::string& name, std::span<const std::uint8_t> bytes) {
  blobs_[name].assign(bytes.begin(), bytes.end());
  return Status();
}

Result<std::optional<std::vector<std::uint8_t>>> MemoryLibrary::get_blob(const std::string& name) const {
  const auto it = blobs_.find(name);
  if (it == blobs_.end()) return std::optional<std::vector<std::uint8_t>>();
  return std::optional<std::vector<std::uint8_t>>(it->second);
}

Status MemoryLibrary::put_index(const std::string& index, std::span<const std::uint8_t> space, std::span<const IndexEntry> entries) {
  std::map<std::pair<std::int32_t, std::int64_t>, IndexEntry> fresh;
  std::set<std::int64_t> seen;
  for (const IndexEntry& e : entries) {
    const auto shape = std::find_if(shapes_.begin(), shapes_.end(), [&](const LibraryShape& s) { return s.id == e.id; });
    if (shape == shapes_.end() || !seen.insert(e.id).second) {
      return Status(ErrorCode::kInvalidArgument, "library index " + index + ": shape " + std::to_string(e.id) + " is not stored or is given twice");
    }
    IndexEntry& kept = fresh[{e.list, e.id}] = e;
    kept.style = shape->style;
    kept.function = shape->function;
  }
  indexes_[index] = std::move(fresh);
  return put_blob(index, space);
}

Status MemoryLibrary::scan_index(const std::string& index, std::span<const std::int32_t> lists,
                                 const std::function<Status(IndexEntry&&)>& visit) const {
  const auto it = indexes_.find(index);
  if (it == indexes_.end()) return Status();
  if (lists.empty()) {
    for (const auto& [key, e] : it->second) TS_RETURN_IF_ERROR(visit(IndexEntry(e)));
    return Status();
  }
  for (std::int32_t list : lists) {
    for (auto e = it->second.lower_bound({list, 0}); e != it->second.end() && e->first.first == list; ++e) TS_RETURN_IF_ERROR(visit(IndexEntry(e->second)));
  }
  return Status();
}

}  // namespace turnstyle
