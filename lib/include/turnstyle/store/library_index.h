// A library's signature index (issue 39): one per learned library model, over the labelled
// shapes of its feature options — each shape's compact signature (signature.h) filed under its
// nearest coarse list, kept by the store (LibraryStore::put_index / scan_index) beside the
// shapes. Built by `library learn`, kept current by adding (LibraryIndexer fills a new shape's
// entries in its transaction) and removing (the store drops a removed shape's entries); a
// query reads the entries of the few lists nearest to it and hands the nearest candidates to
// the exact D_f (library_model.h).
#pragma once
#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "turnstyle/base/status.h"
#include "turnstyle/store/library.h"
#include "turnstyle/store/library_model.h"
#include "turnstyle/store/signature.h"

namespace turnstyle {

/// The name an index is kept under: one per metric set and feature options, like its model.
std::string library_index_name(MetricSet metrics, const FeatureOptions& features);

/// A loaded index's space, valid for the model it was built under.
struct LibraryIndex {
  std::string name;
  SignatureSpace space;
};

/// What building an index did.
struct LibraryIndexSummary {
  std::size_t entries = 0, lists = 0, sample = 0;
  int dimensions = 0;
};

/// Builds (or rebuilds) `model`'s index over the store's labelled shapes of its options: the
/// principal directions from a seeded sample of `options.sample` shapes, then every shape
/// encoded, the lists fitted to the codes, and everything stored in one put_index. Memory: the
/// sample's embeddings and one entry (~100 bytes) per shape. kInvalidArgument with fewer than
/// two labelled shapes.
Result<LibraryIndexSummary> build_library_index(LibraryStore& store, const LibraryModel& model, const SignatureOptions& options = {});

/// `model`'s index; std::nullopt when none was built, or when the one kept was built under
/// another model (the library was learned again since; then `*stale` is set).
Result<std::optional<LibraryIndex>> load_library_index(const LibraryStore& store, const LibraryModel& model, bool* stale = nullptr);

/// The entries of the `count` indexed shapes nearest to `query` in signature space among the
/// entries of the `probes` nearest lists (0: the index's default), restricted to `functions`
/// when given; ascending by id, each with its `query_distance`. `search` counts what was read
/// (added to what it holds).
Result<std::vector<IndexEntry>> index_candidates(const LibraryStore& store, const LibraryModel& model, const LibraryIndex& index,
                                                   const ShapeFeatures& query, std::span<const std::string> functions, std::size_t count,
                                                   std::size_t probes, LibrarySearch& search);

/// One kept index, as `library info` reports it.
struct LibraryIndexReport {
  std::string name;
  std::size_t entries = 0, lists = 0;
  int dimensions = 0;
  bool stale = false;  ///< built under another model than the one kept (learned again since)
};
/// The signature indexes kept for these feature options (feature_options_key values), with
/// their entries counted (one pass over each index's entries).
Result<std::vector<LibraryIndexReport>> describe_library_indexes(const LibraryStore& store, std::span<const std::string> option_keys);

/// Fills the index entries of shapes about to be added to `store`, for every index the store
/// keeps for a shape's options and labels (a shape without both labels gets none). Loads each
/// model and index once; an index whose model was learned again since, or that this build
/// cannot read, is left alone (only the store's I/O errors are returned).
class LibraryIndexer {
 public:
  explicit LibraryIndexer(const LibraryStore& store) : store_(&store) {}
  /// Sets `shape.index_entries`.
  Status annotate(LibraryShape& shape);

 private:
  struct Loaded {
    std::string name;
    LibraryModel model;
    SignatureSpace space;
  };
  const LibraryStore* store_;
  std::map<std::string, std::vector<Loaded>> by_options_;  ///< feature_options_key → the indexes of those options
};

}  // namespace turnstyle
