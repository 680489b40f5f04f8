// A shape library: labelled shapes' features with where each came from, kept by a store the
// core knows only through this interface (the SQLite store is in adapters/; MemoryLibrary here
// for tests and small embedded libraries). Models are trained from a library's labelled
// shapes; the library grows one shape at a time without recomputing the others.
#pragma once
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "turnstyle/base/status.h"
#include "turnstyle/decide/model.h"
#include "turnstyle/shape/features.h"

namespace turnstyle {

/// One shape's entry in a signature index (library_index.h): the coarse list it falls in and
/// its signature (signature.h), with the shape's labels, so that a query filters on them without
/// reading the shape.
struct IndexEntry {
  std::int64_t id = 0;  ///< the shape's
  std::int32_t list = 0;
  std::string style, function;
  std::vector<std::int8_t> code;
  float query_distance = 0;  ///< to the query in signature space, as index_candidates found it (stores leave 0)
};

/// One shape of a library.
struct LibraryShape {
  std::int64_t id = 0;         ///< the store's, > 0 once stored
  std::string source;          ///< a path as the manifest wrote it, or "JOURNAL#scan_id"
  std::string sha256;          ///< of the input bytes, 64 lowercase hex digits
  std::string style, function; ///< "" = unknown
  FeatureOptions options;      ///< what the features were computed with
  ShapeFeatures features;
  /// feature_options_key(options), filled by every scan — also one without features, which
  /// leaves `options` default; add() ignores it.
  std::string options_key = {};
  /// Entries for signature indexes, by index name (library_index.h): add() stores them in the
  /// shape's transaction, with the shape's id and labels (their `id`, `style` and `function`
  /// are ignored). Scans leave this empty.
  std::vector<std::pair<std::string, IndexEntry>> index_entries = {};
};

/// Counts of a library.
struct LibrarySummary {
  std::size_t shapes = 0;
  std::map<std::string, std::size_t> by_style, by_function;  ///< "" for unknown
  std::map<std::string, std::size_t> by_options;             ///< feature_options_key → shapes
};

/// Which shapes a scan visits, and what of them it reads. A store may answer from an index
/// (the SQLite store has one on options and function) without reading the other shapes.
struct LibraryFilter {
  std::string options = {};                         ///< feature_options_key; "" = any options
  std::vector<std::string> functions = {};          ///< only shapes of these functions; empty = any
  std::vector<std::string> styles = {};             ///< only shapes of these styles; empty = any
  std::optional<std::vector<std::int64_t>> ids = {};  ///< only these shapes (any order)
  bool labelled = false;                            ///< only shapes with both labels
  /// false: labels and provenance only — `options` and `features` are left default, and no
  /// feature blob is read or decoded (a pass over labels costs what the labels cost).
  bool features = true;
  /// Workers a store may decode feature blobs on (0 = hardware concurrency); the visits come
  /// in id order, on the caller's thread, whatever the count.
  unsigned threads = 1;
};

/// What a store does. Every call is all or nothing: an error leaves the store as it was.
class LibraryStore {
 public:
  virtual ~LibraryStore() = default;
  /// The id of the shape stored for this input (sha256) with these feature options, 0 when
  /// there is none.
  virtual Result<std::int64_t> find(const std::string& sha256, const FeatureOptions& options) const = 0;
  /// Stores one shape (durably, before returning) and returns its id; kInvalidArgument when
  /// one of the same input and options is stored.
  virtual Result<std::int64_t> add(const LibraryShape& shape) = 0;
  /// Stores many shapes in one transaction (durably, before returning), all or none; the ids
  /// in order. What a merge or a synthesized library uses: one sync instead of one per shape.
  virtual Result<std::vector<std::int64_t>> add_all(std::span<const LibraryShape> shapes) = 0;
  /// Removes the shapes whose source is `source`; returns how many there were.
  virtual Result<std::size_t> remove_source(const std::string& source) = 0;
  /// Visits the shapes `filter` selects in id order, one at a time (memory bounded by one
  /// shape), as one consistent state of the store; stops at the first error of `visit` and
  /// returns it. Each shape is the visitor's to keep (it may move from it).
  virtual Status scan(const LibraryFilter& filter, const std::function<Status(LibraryShape&&)>& visit) const = 0;
  /// Keeps a named blob beside the shapes (what was learned from them, see library_model.h),
  /// replacing one of that name.
  virtual Status put_blob(const std::string& name, std::span<const std::uint8_t> bytes) = 0;
  /// The named blob, std::nullopt when there is none.
  virtual Result<std::optional<std::vector<std::uint8_t>>> get_blob(const std::string& name) const = 0;
  /// Replaces every entry of signature index `index` by `entries` (their ids must be stored
  /// shapes', each once), together with the index's named blob `space` (put_blob), in one
  /// transaction. Removing a shape removes its entries.
  virtual Status put_index(const std::string& index, std::span<const std::uint8_t> space, std::span<const IndexEntry> entries) = 0;
  /// Visits the entries of index `index` in `lists` (every list when empty), list by list in
  /// the order given, by id within a list, as one consistent state of the store.
  virtual Status scan_index(const std::string& index, std::span<const std::int32_t> lists,
                            const std::function<Status(IndexEntry&&)>& visit) const = 0;

  /// Every shape, with its features.
  Status for_each(const std::function<Status(const LibraryShape&)>& visit) const { return scan({}, visit); }
};

/// Whether `shape` passes `filter` (what a store without an index tests per shape).
bool matches(const LibraryFilter& filter, const LibraryShape& shape);

/// Counts by label and by feature options, from one pass over the store.
Result<LibrarySummary> summarize(const LibraryStore& store);

/// The labelled shapes (both labels known) computed with `options`, in id order, as a model's
/// training set; kInvalidArgument when there are none.
Result<std::vector<TrainingShape>> training_shapes(const LibraryStore& store, const FeatureOptions& options);

/// What merge_library did.
struct LibraryMergeCounts {
  std::size_t added = 0;    ///< shapes of `from` now in `into`
  std::size_t skipped = 0;  ///< shapes of `from` that `into` held already (same input and options)
};

/// Adds to `into` every shape of `from` it does not hold (same sha256 and feature options), in
/// `from`'s id order, `batch` shapes per add_all (one transaction each): merging the shards of
/// one `library add` in shard order gives the library one run over all inputs gives. A merge
/// cut short keeps whole batches, and running it again adds the rest. Named blobs (learned
/// models) are not merged: they describe the shapes they were learned from. Memory is bounded
/// by one batch; kInvalidArgument when `from` and `into` are one store or `batch` is 0.
/// `prepare`, when given, sees each shape before it is added (what fills its index entries for
/// `into`'s signature indexes, library_index.h).
Result<LibraryMergeCounts> merge_library(const LibraryStore& from, LibraryStore& into, std::size_t batch = 256,
                                         const std::function<Status(LibraryShape&)>& prepare = {});

/// A store in memory (no I/O): what a test or a small embedded library uses.
class MemoryLibrary final : public LibraryStore {
 public:
  Result<std::int64_t> find(const std::string& sha256, const FeatureOptions& options) const override;
  Result<std::int64_t> add(const LibraryShape& shape) override;
  Result<std::vector<std::int64_t>> add_all(std::span<const LibraryShape> shapes) override;
  Result<std::size_t> remove_source(const std::string& source) override;
  Status scan(const LibraryFilter& filter, const std::function<Status(LibraryShape&&)>& visit) const override;
  Status put_blob(const std::string& name, std::span<const std::uint8_t> bytes) override;
  Result<std::optional<std::vector<std::uint8_t>>> get_blob(const std::string& name) const override;
  Status put_index(const std::string& index, std::span<const std::uint8_t> space, std::span<const IndexEntry> entries) override;
  Status scan_index(const std::string& index, std::span<const std::int32_t> lists, const std::function<Status(IndexEntry&&)>& visit) const override;

 private:
  std::vector<LibraryShape> shapes_;
  std::map<std::string, std::vector<std::uint8_t>> blobs_;
  std::map<std::string, std::map<std::pair<std::int32_t, std::int64_t>, IndexEntry>> indexes_;  ///< by (list, id)
  std::int64_t next_id_ = 1;
};

/// Checks what a store may keep: a source, a sha256 of 64 lowercase hex digits, labels
/// without control characters.
Status check_library_shape(const LibraryShape& shape);

}  // namespace turnstyle
