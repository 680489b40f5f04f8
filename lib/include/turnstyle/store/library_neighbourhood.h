// A library too large to hold as a model, seen from a group of scans (issue 39): the styles
// of the shapes nearest to each scan in signature space (library_index.h), whole — a set's
// other pieces, a patient's other teeth — held as a model with the library's learned metric.
// What a session classifies each scan against and makes its group decisions with (§7.2.1,
// §7.2.2, §7.3.2) when its model is a library: LibrarySource, a ModelSource.
#pragma once
#include <cstddef>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "turnstyle/decide/model_source.h"
#include "turnstyle/store/library.h"
#include "turnstyle/store/library_index.h"
#include "turnstyle/store/library_model.h"

namespace turnstyle {

struct NeighbourhoodOptions {
  /// `neighbours`: per scan, the nearest indexed shapes (of any function) whose styles are
  /// taken; `probes`, `threads` as for a query. `exact` or no index: every labelled shape.
  LibraryQueryOptions query = {};
  /// false: each scan's `query.candidates` nearest indexed shapes alone, the shapes
  /// classify_in_library compares (a scan's classification); true: whole styles, as below.
  bool whole_styles = true;
  std::size_t styles = 32;        ///< at most: those nearest to the scans as a group (library_neighbourhood)
  std::size_t max_shapes = 8192;  ///< kLimitExceeded beyond: memory is each shape's features
  /// 0: a model for queries only (query_model); otherwise D_f between its shapes too
  /// (model_with_metric, for multi-step sorting) — of the nearest styles as many as fit in this
  /// many pairs (kLimitExceeded when not even the nearest one does, or when every shape is taken
  /// and they do not fit).
  std::size_t max_pairs = 0;
};

struct LibraryNeighbourhood {
  Model model;                      ///< the shapes chosen, in id order
  std::vector<std::string> styles;  ///< the styles chosen, by name (empty: every shape was taken)
  LibrarySearch search;             ///< how: `indexed`, the entries read, `candidates` = the model's shapes
};

/// The library's labelled shapes of `model`'s options near `scans`: with `index` (and not
/// `options.query.exact`), the `options.styles` styles nearest to the scans as a group, with all
/// their shapes: ascending by the sum over the scans of the signature distance to the style's
/// nearest shape among the scan's `options.query.neighbours` nearest (the farthest of those
/// where the style has none); otherwise every labelled shape (`search.note` says why).
/// With `whole_styles` false, the union of each scan's `options.query.candidates` nearest indexed
/// shapes instead. kInvalidArgument for no scan or no shape found.
Result<LibraryNeighbourhood> library_neighbourhood(const LibraryStore& store, const LibraryModel& model, const std::optional<LibraryIndex>& index,
                                                   std::span<const ShapeFeatures> scans, const NeighbourhoodOptions& options = {});

/// A library as a ModelSource: each call gives the neighbourhood of its scans, read through one
/// store that serves one call at a time (a store connection serves one thread). The index is
/// loaded once, when the source is made.
class LibrarySource final : public ModelSource {
 public:
  /// `multistep_pairs`: the bound of a pairwise model (multi-step sorting); `options.max_pairs`
  /// is ignored.
  static Result<std::shared_ptr<const LibrarySource>> open(std::shared_ptr<const LibraryStore> store, LibraryModel model,
                                                           const NeighbourhoodOptions& options, std::size_t multistep_pairs);

  const Model& metric() const override { return model_.metric; }
  /// kClassify: each scan's nearest shapes (whole_styles false); kGroup: whole styles;
  /// kPairwise: whole styles within the multi-step bound, with D_f between them.
  Result<std::shared_ptr<const Model>> model_for(std::span<const ShapeFeatures> scans, ModelUse use) const override;
  /// Whether the library's index is used, and if not, why ("" when it is).
  bool indexed() const { return index_.has_value(); }
  const std::string& note() const { return note_; }

 private:
  LibrarySource(std::shared_ptr<const LibraryStore> store, LibraryModel model, std::optional<LibraryIndex> index, NeighbourhoodOptions options,
                std::size_t multistep_pairs, std::string note);
  std::shared_ptr<const LibraryStore> store_;
  LibraryModel model_;
  std::optional<LibraryIndex> index_;
  NeighbourhoodOptions options_;
  std::size_t multistep_pairs_;
  std::string note_;
  mutable std::mutex store_mutex_;  ///< one read of the store at a time
};

/// A library's labelled shapes as a ModelSource, what serve --library and the C API classify
/// and decide with: with a usable index a LibrarySource (its multi-step models within
/// `max_pairs` pairs); without one the shapes held whole (library_as_model, kLimitExceeded
/// beyond `max_pairs` pairs, D_f computed on `threads`).
Result<std::shared_ptr<const ModelSource>> library_model_source(std::shared_ptr<const LibraryStore> store, LibraryModel model,
                                                                std::size_t max_pairs, const NeighbourhoodOptions& options = {},
                                                                unsigned threads = 0);

}  // namespace turnstyle
