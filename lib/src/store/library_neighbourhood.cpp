#include "turnstyle/store/library_neighbourhood.h"

#include <algorithm>
#include <map>
#include <utility>

namespace turnstyle {
namespace {

/// The styles nearest to the scans as a group, at most `options.styles`, nearest first: by the sum over the
/// scans of the signature distance to the style's nearest shape among the scan's neighbours —
/// the scan's farthest neighbour's where the style has none — ties by name.
Result<std::vector<std::string>> nearest_styles(const LibraryStore& store, const LibraryModel& model, const LibraryIndex& index,
                                                std::span<const ShapeFeatures> scans, const NeighbourhoodOptions& options, LibrarySearch& search) {
  std::vector<std::map<std::string, double>> best(scans.size());
  std::vector<double> farthest(scans.size(), 0.0);
  std::map<std::string, double> score;
  for (std::size_t q = 0; q < scans.size(); ++q) {
    TS_ASSIGN_OR_RETURN(std::vector<IndexEntry> found,
                        index_candidates(store, model, index, scans[q], {}, options.query.neighbours, options.query.probes, search));
    for (const IndexEntry& e : found) {
      const auto [at, inserted] = best[q].emplace(e.style, e.query_distance);
      if (!inserted) at->second = std::min<double>(at->second, e.query_distance);
      farthest[q] = std::max<double>(farthest[q], e.query_distance);
      score.emplace(e.style, 0.0);
    }
  }
  std::vector<std::pair<double, std::string>> ranked;
  for (const auto& [style, unused] : score) {
    double sum = 0;
    for (std::size_t q = 0; q < scans.size(); ++q) {
      const auto at = best[q].find(style);
      sum += at == best[q].end() ? farthest[q] : at->second;
    }
    ranked.emplace_back(sum, style);
  }
  std::sort(ranked.begin(), ranked.end());
  std::vector<std::string> styles;
  for (std::size_t i = 0; i < std::min(options.styles, ranked.size()); ++i) styles.push_back(std::move(ranked[i].second));
  return styles;
}

std::size_t pairs_of(std::size_t n) { return n < 2 ? 0 : n * (n - 1) / 2; }

}  // namespace

Result<LibraryNeighbourhood> library_neighbourhood(const LibraryStore& store, const LibraryModel& model, const std::optional<LibraryIndex>& index,
                                                   std::span<const ShapeFeatures> scans, const NeighbourhoodOptions& options) {
  if (scans.empty()) return Status(ErrorCode::kInvalidArgument, "library neighbourhood: no scan");
  LibraryNeighbourhood out;
  std::vector<std::string> ranked;  // the styles chosen, nearest first (empty: every shape)
  LibraryFilter filter{.options = feature_options_key(model.metric.features), .labelled = true, .threads = options.query.threads};
  if (options.query.exact) {
    out.search.note = "exact scan asked for";
  } else if (!index) {
    out.search.note = "no index (run turnstyle library learn)";
  } else if (!options.whole_styles) {
    std::vector<std::int64_t> ids;
    for (const ShapeFeatures& scan : scans) {
      TS_ASSIGN_OR_RETURN(std::vector<IndexEntry> found,
                          index_candidates(store, model, *index, scan, {}, options.query.candidates, options.query.probes, out.search));
      for (const IndexEntry& e : found) ids.push_back(e.id);
    }
    std::sort(ids.begin(), ids.end());
    ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
    if (ids.empty()) {
      out.search.indexed = false;
      out.search.note = "the index found no candidate in the lists it read";
    } else {
      filter.ids = std::move(ids);
    }
  } else {
    TS_ASSIGN_OR_RETURN(ranked, nearest_styles(store, model, *index, scans, options, out.search));
    out.search.indexed = !ranked.empty();
    if (ranked.empty()) out.search.note = "the index found no candidate in the lists it read";
    filter.styles = ranked;
  }
  std::vector<TrainingShape> shapes;
  TS_RETURN_IF_ERROR(store.scan(filter, [&](LibraryShape&& s) -> Status {
    if (shapes.size() >= options.max_shapes) {
      return Status(ErrorCode::kLimitExceeded, "library neighbourhood: more than " + std::to_string(options.max_shapes) +
                                                   " shapes (fewer styles, or an index: turnstyle library learn)");
    }
    shapes.push_back({s.source, s.style, s.function, std::move(s.features)});
    return Status();
  }));
  if (shapes.empty()) return Status(ErrorCode::kInvalidArgument, "library neighbourhood: no labelled shape computed with " + filter.options);
  if (options.max_pairs > 0 && !ranked.empty()) {
    // With pairs: the nearest styles that fit in the bound.
    std::map<std::string, std::size_t> per_style;
    for (const TrainingShape& t : shapes) ++per_style[t.style];
    std::size_t kept = 0, n = 0;
    while (kept < ranked.size() && pairs_of(n + per_style[ranked[kept]]) <= options.max_pairs) n += per_style[ranked[kept++]];
    if (kept == 0) {
      return Status(ErrorCode::kLimitExceeded, "library neighbourhood: the nearest style's " + std::to_string(per_style[ranked[0]]) +
                                                   " shapes have more than the " + std::to_string(options.max_pairs) + " pairs allowed");
    }
    ranked.resize(kept);
    std::erase_if(shapes, [&](const TrainingShape& t) { return std::find(ranked.begin(), ranked.end(), t.style) == ranked.end(); });
  }
  out.styles = ranked;
  std::sort(out.styles.begin(), out.styles.end());
  const std::size_t n = shapes.size();
  out.search.candidates = n;
  if (options.max_pairs == 0) {
    TS_ASSIGN_OR_RETURN(out.model, query_model(std::move(shapes), model.metric));
    return out;
  }
  if (pairs_of(n) > options.max_pairs) {
    return Status(ErrorCode::kLimitExceeded, "library neighbourhood: " + std::to_string(n) + " shapes have " + std::to_string(pairs_of(n)) +
                                                 " pairs, more than the " + std::to_string(options.max_pairs) + " allowed");
  }
  TS_ASSIGN_OR_RETURN(out.model, model_with_metric(std::move(shapes), model.metric, options.query.threads));
  return out;
}

LibrarySource::LibrarySource(std::shared_ptr<const LibraryStore> store, LibraryModel model, std::optional<LibraryIndex> index,
                             NeighbourhoodOptions options, std::size_t multistep_pairs, std::string note)
    : store_(std::move(store)),
      model_(std::move(model)),
      index_(std::move(index)),
      options_(options),
      multistep_pairs_(multistep_pairs),
      note_(std::move(note)) {}

Result<std::shared_ptr<const LibrarySource>> LibrarySource::open(std::shared_ptr<const LibraryStore> store, LibraryModel model,
                                                                 const NeighbourhoodOptions& options, std::size_t multistep_pairs) {
  if (!store) return Status(ErrorCode::kInvalidArgument, "library source: no store");
  bool stale = false;
  TS_ASSIGN_OR_RETURN(std::optional<LibraryIndex> index, load_library_index(*store, model, &stale));
  std::string note;
  if (!index) note = stale ? "the index was built under an earlier model (run turnstyle library learn)" : "no index (run turnstyle library learn)";
  return std::shared_ptr<const LibrarySource>(
      new LibrarySource(std::move(store), std::move(model), std::move(index), options, multistep_pairs, std::move(note)));
}

Result<std::shared_ptr<const Model>> LibrarySource::model_for(std::span<const ShapeFeatures> scans, ModelUse use) const {
  NeighbourhoodOptions o = options_;
  o.whole_styles = use != ModelUse::kClassify;
  o.max_pairs = use == ModelUse::kPairwise ? std::max<std::size_t>(multistep_pairs_, 1) : 0;
  const std::lock_guard<std::mutex> lock(store_mutex_);
  TS_ASSIGN_OR_RETURN(LibraryNeighbourhood near, library_neighbourhood(*store_, model_, index_, scans, o));
  return std::make_shared<const Model>(std::move(near.model));
}

Result<std::shared_ptr<const ModelSource>> library_model_source(std::shared_ptr<const LibraryStore> store, LibraryModel model,
                                                                std::size_t max_pairs, const NeighbourhoodOptions& options, unsigned threads) {
  if (!store) return Status(ErrorCode::kInvalidArgument, "library source: no store");
  TS_ASSIGN_OR_RETURN(std::shared_ptr<const LibrarySource> near, LibrarySource::open(store, model, options, max_pairs));
  if (near->indexed()) return std::shared_ptr<const ModelSource>(std::move(near));
  TS_ASSIGN_OR_RETURN(Model held, library_as_model(*store, model, max_pairs, threads));
  return std::shared_ptr<const ModelSource>(std::make_shared<const HeldModel>(std::make_shared<const Model>(std::move(held))));
}

}  // namespace turnstyle
