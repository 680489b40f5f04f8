// A shape library: labelled shapes' features with where each came from, kept by a store the
// core knows only through this interface (the SQLite store is in adapters/; MemoryLibrary here
// for tests and small embedded libraries). Models are trained from a library's labelled
// shapes; the library grows one shape at a time without recomputing the others.
#pragma once
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "turnstyle/model.h"
#include "turnstyle/processor.h"
#include "turnstyle/status.h"

namespace turnstyle {

/// One shape of a library.
struct LibraryShape {
  std::int64_t id = 0;         ///< the store's, > 0 once stored
  std::string source;          ///< a path as the manifest wrote it, or "JOURNAL#scan_id"
  std::string sha256;          ///< of the input bytes, 64 lowercase hex digits
  std::string style, function; ///< "" = unknown
  FeatureOptions options;      ///< what the features were computed with
  ShapeFeatures features;
};

/// Counts of a library.
struct LibrarySummary {
  std::size_t shapes = 0;
  std::map<std::string, std::size_t> by_style, by_function;  ///< "" for unknown
  std::map<std::string, std::size_t> by_options;             ///< feature_options_key → shapes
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
  /// Removes the shapes whose source is `source`; returns how many there were.
  virtual Result<std::size_t> remove_source(const std::string& source) = 0;
  /// Visits every shape in id order, one at a time (memory bounded by one shape); stops at the
  /// first error of `visit` and returns it.
  virtual Status for_each(const std::function<Status(const LibraryShape&)>& visit) const = 0;
};

/// Counts by label and by feature options, from one pass over the store.
Result<LibrarySummary> summarize(const LibraryStore& store);

/// The labelled shapes (both labels known) computed with `options`, in id order, as a model's
/// training set; kInvalidArgument when there are none.
Result<std::vector<TrainingShape>> training_shapes(const LibraryStore& store, const FeatureOptions& options);

/// A store in memory (no I/O): what a test or a small embedded library uses.
class MemoryLibrary final : public LibraryStore {
 public:
  Result<std::int64_t> find(const std::string& sha256, const FeatureOptions& options) const override;
  Result<std::int64_t> add(const LibraryShape& shape) override;
  Result<std::size_t> remove_source(const std::string& source) override;
  Status for_each(const std::function<Status(const LibraryShape&)>& visit) const override;

 private:
  std::vector<LibraryShape> shapes_;
  std::int64_t next_id_ = 1;
};

/// Checks what a store may keep: a source, a sha256 of 64 lowercase hex digits, labels
/// without control characters.
Status check_library_shape(const LibraryShape& shape);

}  // namespace turnstyle
