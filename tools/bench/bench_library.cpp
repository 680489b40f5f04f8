// The shape library at scale (issue 21's targets): SQLite libraries of n = 10³, 10⁴, 10⁵ shapes
// (n / F styles × F functions, default F = 32 as a full adult dentition) whose features are
// synthesized (synth::synthetic_shape_features: no mesh is made or described — say so beside
// any number from here), then, each phase in its own child process so that its peak RSS is its
// own: storing (add_all in transactions of 1000), learning (learn_library_model with the
// default bound of pairs), a replacement query (a patient of P shapes of a style not in the
// library, one missing function, top 10) and a classification (one query against every
// labelled shape). At the smallest size also the error of the sampled learning against every
// pair: the weights, and the top-10 candidates under both (when it is at most 2000: every pair
// of 10⁴ shapes is 5·10⁷).
// With each library's model its signature index is built (library_index.h), and classification
// through it is compared with the exact scan (recall of the exact top 10, labels, times; one
// cold query when run as root). The group phase decides on new patients through the library's
// neighbourhoods (library_neighbourhood.h), against the exact decision up to 20 000 shapes.
// Usage: bench_library DIR [--sizes 1000,10000,100000] [--functions 32] [--patient 7]
//                          [--descriptors outline|3d|all|spectral] [--threads 2] [--reuse 1] [--queries 20] [--probes 0]
//                          [--phases replace,classify,indexed,group] [--settings 16x512,32x1024] [--first-query 0]
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "turnstyle/io/sqlite_library.h"
#include "turnstyle/shape/feature_blob.h"
#include "turnstyle/store/library_index.h"
#include "turnstyle/decide/group.h"
#include "turnstyle/store/library_model.h"
#include "turnstyle/store/library_neighbourhood.h"
#include "turnstyle/synth/synthetic.h"

#include "bench_usage.h"

using namespace turnstyle;
using Clock = std::chrono::steady_clock;

namespace {

struct Setup {
  std::filesystem::path dir;
  std::vector<std::size_t> sizes = {1000, 10000, 100000};
  int functions = 32, patient = 7;
  MetricSet metrics = MetricSet::kDescriptors;
  unsigned threads = 2;
  bool reuse = false;  ///< --reuse: a library left by an earlier run is queried again, not rebuilt
  int queries = 20;    ///< --queries: indexed classifications compared with the exact scan
  std::size_t probes = 0;  ///< --probes: lists an indexed query reads (0: the index's default)
  /// --settings PxC,...: further (probes, candidates) of indexed classification, each measured
  /// against the same exact scans as the default.
  std::vector<std::pair<std::size_t, std::size_t>> settings;
  int first_query = 0;  ///< --first-query: the queries are numbers first_query … first_query + queries − 1
  std::string phases = "replace,classify,indexed";  ///< --phases: the query phases run (each reads the library)
  bool runs(const char* phase) const { return ("," + phases + ",").find("," + std::string(phase) + ",") != std::string::npos; }
  FeatureOptions options() const { return metric_feature_options(metrics, false); }
};

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

/// Runs `body` in a child process; returns its exit code and prints its peak RSS.
bool in_child(const char* phase, const std::function<bool()>& body) {
  std::fflush(stdout);
  const pid_t pid = fork();
  if (pid == 0) {
    const bool ok = body();
    std::fflush(stdout);
    _exit(ok ? 0 : 1);
  }
  int status = 0;
  rusage usage{};
  wait4(pid, &status, 0, &usage);
  std::printf("    %-9s peak RSS %.0f MB\n", phase, static_cast<double>(usage.ru_maxrss) / 1024.0);
  return WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

bool report(const Status& s, const char* what) {
  if (s.ok()) return true;
  std::fprintf(stderr, "bench_library: %s: %s\n", what, s.to_string().c_str());
  return false;
}

std::string sha_of(std::size_t i) {
  char buf[65];
  std::snprintf(buf, sizeof buf, "%064zx", i + 1);
  return buf;
}

bool ingest(const Setup& setup, std::size_t n, const std::filesystem::path& db) {
  std::filesystem::remove(db);
  std::filesystem::remove(db.string() + "-wal");
  auto store = io::SqliteLibrary::open(db, io::LibraryAccess::kCreate);
  if (!report(store.status(), "open")) return false;
  const FeatureOptions o = setup.options();
  const auto start = Clock::now();
  std::vector<LibraryShape> chunk;
  for (std::size_t i = 0; i < n; ++i) {
    const int style = static_cast<int>(i / static_cast<std::size_t>(setup.functions)), function = static_cast<int>(i % static_cast<std::size_t>(setup.functions));
    chunk.push_back({0, "synthetic/" + std::to_string(i), sha_of(i), "s" + std::to_string(style), "f" + std::to_string(function), o,
                     synth::synthetic_shape_features(style, function, o, 7)});
    if (chunk.size() == 1000 || i + 1 == n) {
      if (!report((*store)->add_all(chunk).status(), "add_all")) return false;
      chunk.clear();
    }
  }
  const double t = seconds_since(start);
  std::printf("    store     %.1f s  %.0f shapes/s (synthesizing included), file %.0f MB\n", t, static_cast<double>(n) / t,
              static_cast<double>(std::filesystem::file_size(db)) / 1e6);
  return true;
}

Result<LibraryModel> learn(const Setup& setup, const LibraryStore& store, std::size_t max_pairs) {
  LibraryLearningOptions lo;
  lo.model = {.metrics = setup.metrics, .threads = setup.threads};
  lo.max_pairs = max_pairs;
  return learn_library_model(store, setup.options(), lo);
}

/// The patient: shapes of functions 1..P of a style the library does not have.
std::vector<ShapeFeatures> patient_features(const Setup& setup, int style) {
  std::vector<ShapeFeatures> out;
  for (int f = 1; f <= setup.patient; ++f) out.push_back(synth::synthetic_shape_features(style, f, setup.options(), 7));
  return out;
}

std::vector<std::string> patient_functions(const Setup& setup) {
  std::vector<std::string> out;
  for (int f = 1; f <= setup.patient; ++f) out.push_back("f" + std::to_string(f));
  return out;
}

/// A library opened as the CLI's queries open one (checked on reading), with its learned model.
struct Learned {
  std::unique_ptr<io::SqliteLibrary> store;
  LibraryModel model;
};
std::optional<Learned> open_learned(const Setup& setup, const std::filesystem::path& db) {
  auto store = io::SqliteLibrary::open(db, io::LibraryAccess::kReadOnly, io::IntegrityCheck::kOnRead);
  if (!report(store.status(), "open")) return std::nullopt;
  auto model = load_library_model(**store, setup.metrics, setup.options());
  if (!report(model.status(), "load")) return std::nullopt;
  return Learned{std::move(*store), std::move(*model)};
}

bool query(const Setup& setup, std::size_t n, const std::filesystem::path& db) {
  auto opened = open_learned(setup, db);
  if (!opened) return false;
  auto& [store, model] = *opened;
  const int style = static_cast<int>(n / static_cast<std::size_t>(setup.functions)) + 1;
  const std::vector<ShapeFeatures> patient = patient_features(setup, style);
  const std::vector<std::string> functions = patient_functions(setup);
  double best = 1e300, first = 0;
  std::string top;
  for (int run = 0; run < 3; ++run) {
    const auto start = Clock::now();
    auto c = replace_from_library(*store, model, patient, functions, "f0", ReplacementStrategy::kWeighted, 10, {.threads = setup.threads, .exact = true});
    const double t = seconds_since(start);
    if (!report(c.status(), "replace")) return false;
    if (run == 0) first = t, top = c->empty() ? "" : c->front().style;
    best = std::min(best, t);
  }
  // The store's share: the same shapes read and decoded, nothing computed.
  double reading = 1e300;
  for (int run = 0; run < 3; ++run) {
    const auto start = Clock::now();
    std::size_t shapes = 0;
    if (!report(store->scan({.options = feature_options_key(setup.options()), .functions = functions, .labelled = true},
                               [&](const LibraryShape&) { return ++shapes, Status(); }),
                "scan")) {
      return false;
    }
    reading = std::min(reading, seconds_since(start));
  }
  std::printf("    replace   %.3f s (first %.3f s; reading the patient's functions alone %.3f s), top candidate %s\n", best, first, reading,
              top.c_str());
  return true;
}

bool classify_one(const Setup& setup, std::size_t n, const std::filesystem::path& db) {
  auto opened = open_learned(setup, db);
  if (!opened) return false;
  auto& [store, model] = *opened;
  const int style = static_cast<int>(n / static_cast<std::size_t>(setup.functions)) + 1;
  const auto start = Clock::now();
  auto c = classify_in_library(*store, model, synth::synthetic_shape_features(style, 3, setup.options(), 7), {.threads = setup.threads, .exact = true});
  const double t = seconds_since(start);
  if (!report(c.status(), "classify")) return false;
  std::printf("    classify  %.3f s, function %s (truth f3)\n", t, c->function_names[static_cast<std::size_t>(c->classification.function)].c_str());
  // The prefilter: a second scan of a stored shape (s5, f3), its function known.
  const std::vector<std::string> known = {"f3"};
  const auto again = Clock::now();
  auto p = classify_in_library(*store, model, synth::synthetic_shape_features(5, 3, setup.options(), 7, 1), {.threads = setup.threads, .exact = true}, known);
  const double tp = seconds_since(again);
  if (!report(p.status(), "classify --function")) return false;
  std::printf("    classify, function known (f3): %.3f s, style %s (truth s5), nearest %s\n", tp,
              p->style_names[static_cast<std::size_t>(p->classification.style)].c_str(), p->nearest_source.c_str());
  return true;
}

/// Drops the page cache (root only); false when it cannot.
bool drop_caches() {
  sync();
  std::FILE* f = std::fopen("/proc/sys/vm/drop_caches", "w");
  if (f == nullptr) return false;
  const bool ok = std::fputs("3\n", f) >= 0;
  return std::fclose(f) == 0 && ok;
}

/// Classification through the signature index against the exact scan: for `queries` queries
/// (second scans of stored shapes and shapes of new styles, functions in turn), the share of the
/// exact D_f top 10 that the indexed query compared (recall), label agreement and times; then
/// one cold indexed query (the page cache dropped first, when run as root).
bool classify_indexed(const Setup& setup, std::size_t n, const std::filesystem::path& db) {
  auto opened = open_learned(setup, db);
  if (!opened) return false;
  auto& [store, model] = *opened;
  const int styles = static_cast<int>(n / static_cast<std::size_t>(setup.functions));
  double recall = 0, exact_time = 0, indexed_time = 0, worst = 1;
  int same_style = 0, same_function = 0, first_same = 0, stored_queries = 0;
  int right_exact[2] = {0, 0}, right_indexed[2] = {0, 0};  // style, function of the stored shapes' second scans
  std::size_t entries = 0, lists = 0;
  const int queries = setup.queries;
  struct Tally {
    double recall = 0, worst = 1, time = 0;
    std::size_t entries = 0;
    int nearest = 0, style = 0, function = 0;
  };
  std::vector<Tally> tallies(setup.settings.size());
  for (int q = setup.first_query; q < setup.first_query + queries; ++q) {
    const int function = q % setup.functions;
    const bool stored = q % 2 == 0;  // a second scan of a stored shape, or a new style
    const int style = stored ? (q * 7919) % std::max(styles, 1) : styles + 1 + q;
    const ShapeFeatures query = synth::synthetic_shape_features(style, function, setup.options(), 7, stored ? 1 : 0);
    auto start = Clock::now();
    auto exact = classify_in_library(*store, model, query, {.threads = setup.threads, .exact = true});
    exact_time += seconds_since(start);
    if (!report(exact.status(), "classify (exact)")) return false;
    start = Clock::now();
    auto indexed = classify_in_library(*store, model, query, {.threads = setup.threads, .probes = setup.probes});
    indexed_time += seconds_since(start);
    if (!report(indexed.status(), "classify (indexed)")) return false;
    if (!indexed->search.indexed) {
      std::fprintf(stderr, "bench_library: the query did not use the index: %s\n", indexed->search.note.c_str());
      return false;
    }
    entries += indexed->search.entries;
    lists += indexed->search.lists;
    // The exact top 10 by D_f, and how many of them the indexed query compared.
    std::vector<std::pair<double, std::int64_t>> ranked;
    for (std::size_t i = 0; i < exact->ids.size(); ++i) ranked.emplace_back(exact->classification.distances(static_cast<Eigen::Index>(i)), exact->ids[i]);
    const std::size_t top = std::min<std::size_t>(10, ranked.size());
    std::partial_sort(ranked.begin(), ranked.begin() + static_cast<std::ptrdiff_t>(top), ranked.end());
    auto recall_of = [&](const LibraryClassification& c) {
      std::size_t found = 0;
      for (std::size_t i = 0; i < top; ++i) found += std::find(c.ids.begin(), c.ids.end(), ranked[i].second) != c.ids.end();
      return static_cast<double>(found) / static_cast<double>(top);
    };
    const double r = recall_of(*indexed);
    recall += r;
    worst = std::min(worst, r);
    first_same += indexed->nearest_id == exact->nearest_id;
    auto name = [](const LibraryClassification& c, bool style_side) {
      const int label = style_side ? c.classification.style : c.classification.function;
      const auto& names = style_side ? c.style_names : c.function_names;
      return label < 0 ? std::string("?") : names[static_cast<std::size_t>(label)];
    };
    for (std::size_t k = 0; k < setup.settings.size(); ++k) {
      const auto [probes, candidates] = setup.settings[k];
      const auto at = Clock::now();
      auto other = classify_in_library(*store, model, query, {.threads = setup.threads, .candidates = candidates, .probes = probes});
      Tally& t = tallies[k];
      t.time += seconds_since(at);
      if (!report(other.status(), "classify (indexed, another setting)")) return false;
      const double rk = recall_of(*other);
      t.recall += rk, t.worst = std::min(t.worst, rk), t.entries += other->search.entries;
      t.nearest += other->nearest_id == exact->nearest_id;
      t.style += name(*exact, true) == name(*other, true), t.function += name(*exact, false) == name(*other, false);
    }
    same_style += name(*exact, true) == name(*indexed, true);
    same_function += name(*exact, false) == name(*indexed, false);
    if (stored) {
      ++stored_queries;
      const std::string truth[2] = {"s" + std::to_string(style), "f" + std::to_string(function)};
      for (int side = 0; side < 2; ++side) {
        right_exact[side] += name(*exact, side == 0) == truth[side];
        right_indexed[side] += name(*indexed, side == 0) == truth[side];
      }
    }
  }
  if (queries > 0) {
  std::printf("    indexed classify over %d queries: recall of the exact top 10 %.3f (worst %.1f), nearest the same %d, style the same %d, "
              "function the same %d; %.1f lists and %.0f entries read, %zu candidates\n",
              queries, recall / queries, worst, first_same, same_style, same_function, static_cast<double>(lists) / queries,
              static_cast<double>(entries) / queries, LibraryQueryOptions{}.candidates);
  std::printf("    second scans of %d stored shapes, right: style %d exact / %d indexed, function %d exact / %d indexed\n", stored_queries,
              right_exact[0], right_indexed[0], right_exact[1], right_indexed[1]);
  std::printf("    classify  exact %.3f s, indexed %.4f s (mean of %d, each after its exact scan)\n", exact_time / queries, indexed_time / queries, queries);
  for (std::size_t k = 0; k < setup.settings.size(); ++k) {
    const Tally& t = tallies[k];
    std::printf("    setting   %zu probes, %zu candidates: recall %.3f (worst %.1f), nearest the same %d, style the same %d, function the same %d; "
                "%.0f entries read, %.4f s (mean; warm, after its exact scan)\n",
                setup.settings[k].first, setup.settings[k].second, t.recall / queries, t.worst, t.nearest, t.style, t.function,
                static_cast<double>(t.entries) / queries, t.time / queries);
  }
  }
  // A replacement: the patient of `query`, exact and through the index.
  const std::vector<ShapeFeatures> patient = patient_features(setup, styles + 1);
  const std::vector<std::string> functions = patient_functions(setup);
  auto start = Clock::now();
  auto exact = replace_from_library(*store, model, patient, functions, "f0", ReplacementStrategy::kWeighted, 10, {.threads = setup.threads, .exact = true});
  const double exact_replace = seconds_since(start);
  if (!report(exact.status(), "replace (exact)")) return false;
  double indexed_replace = 1e300;
  LibrarySearch search;
  Result<std::vector<LibraryCandidate>> indexed = std::vector<LibraryCandidate>();
  for (int run = 0; run < 3; ++run) {
    start = Clock::now();
    indexed = replace_from_library(*store, model, patient, functions, "f0", ReplacementStrategy::kWeighted, 10,
                                   {.threads = setup.threads, .probes = setup.probes}, &search);
    indexed_replace = std::min(indexed_replace, seconds_since(start));
    if (!report(indexed.status(), "replace (indexed)")) return false;
  }
  int common = 0;
  for (const LibraryCandidate& x : *indexed) {
    for (const LibraryCandidate& y : *exact) common += x.style == y.style;
  }
  std::printf("    replace   exact %.3f s, indexed %.4f s (best of 3; %zu lists, %zu entries read, %zu shapes ranked): top 10 in common %d, "
              "same first %s\n",
              exact_replace, indexed_replace, search.lists, search.entries, search.candidates, common,
              !indexed->empty() && !exact->empty() && indexed->front().style == exact->front().style ? "yes" : "no");
  if (drop_caches()) {
    auto cold = open_learned(setup, db);
    if (!cold) return false;
    const auto start = Clock::now();
    auto c = classify_in_library(*cold->store, cold->model, synth::synthetic_shape_features(styles + 1, 3, setup.options(), 7), {.threads = setup.threads});
    const double t = seconds_since(start);
    if (!report(c.status(), "classify (cold)")) return false;
    std::printf("    classify  indexed, cold (page cache dropped, the library opened again): %.3f s\n", t);
    double warm = 1e300;
    for (int run = 0; run < 3; ++run) {
      const auto again = Clock::now();
      auto w = classify_in_library(*cold->store, cold->model, synth::synthetic_shape_features(styles + 1, 3, setup.options(), 7), {.threads = setup.threads});
      if (!report(w.status(), "classify (warm)")) return false;
      warm = std::min(warm, seconds_since(again));
    }
    std::printf("    classify  indexed, the same query again (warm): %.4f s (best of 3)\n", warm);
    if (!drop_caches()) return false;
    auto again = open_learned(setup, db);
    if (!again) return false;
    const auto replacing = Clock::now();
    auto r = replace_from_library(*again->store, again->model, patient, functions, "f0", ReplacementStrategy::kWeighted, 10, {.threads = setup.threads});
    if (!report(r.status(), "replace (cold)")) return false;
    std::printf("    replace   indexed, cold: %.3f s\n", seconds_since(replacing));
  } else {
    std::printf("    classify  cold: not measured (dropping the page cache needs root)\n");
  }
  return true;
}

/// A group's decisions through the library's neighbourhoods (library_neighbourhood.h), as a
/// session makes them: `groups` new patients (styles the library lacks), each of every function
/// but f0; per scan its neighbourhood and classification, then the group's neighbourhood, every
/// scan classified against it, the single-step sort as a new style with f0 unavailable and the
/// donors of f0. Against the exact decision (every labelled shape as one query model) where the
/// library has at most 20 000 shapes; then one cold group (page cache dropped, as root).
bool group_decisions(const Setup& setup, std::size_t n, const std::filesystem::path& db) {
  auto opened = open_learned(setup, db);
  if (!opened) return false;
  const std::shared_ptr<const LibraryStore> store(std::move(opened->store));
  const LibraryModel model = std::move(opened->model);
  const int styles = static_cast<int>(n / static_cast<std::size_t>(setup.functions));
  NeighbourhoodOptions near;
  near.query.threads = setup.threads;
  struct Decision {
    std::vector<int> functions;  ///< per scan, in the model's numbering
    std::string donor;           ///< the first donor of f0
    double seconds = 0;
  };
  // The decision of `source`'s model for the whole group.
  auto decide = [&](const ModelSource& source, const std::vector<ShapeFeatures>& scans) -> Result<Decision> {
    const auto start = Clock::now();
    TS_ASSIGN_OR_RETURN(std::shared_ptr<const Model> m, source.model_for(scans, ModelUse::kGroup));
    std::vector<GroupMember> members;
    for (const ShapeFeatures& f : scans) {
      TS_ASSIGN_OR_RETURN(Classification c, classify(*m, f));
      members.push_back({f, std::move(c), {}});
    }
    GroupSortOptions o;
    o.style = "patient";
    TS_ASSIGN_OR_RETURN(const int f0, m->function_id("f0"));
    o.unavailable_functions = {f0};
    TS_ASSIGN_OR_RETURN(GroupSort sorted, sort_group(*m, members, o));
    Decision d;
    for (const ShapeLabel& l : sorted.labels) d.functions.push_back(l.function);
    const std::vector<int> missing = {f0};
    TS_ASSIGN_OR_RETURN(std::vector<GroupReplacement> donors, replace_for_group(*m, members, d.functions, missing, ReplacementStrategy::kWeighted));
    d.donor = m->paths[static_cast<std::size_t>(donors.front().candidates.front().library_index)];
    for (int& f : d.functions) f = static_cast<int>(std::find(model.metric.function_names.begin(), model.metric.function_names.end(),
                                                              m->function_names[static_cast<std::size_t>(f)]) - model.metric.function_names.begin());
    d.seconds = seconds_since(start);
    return d;
  };
  const auto opening = Clock::now();
  auto source = library_model_source(store, model, LibraryLearningOptions{}.max_pairs, near, setup.threads);
  if (!report(source.status(), "library source")) return false;
  const double open_time = seconds_since(opening);
  std::optional<std::shared_ptr<const ModelSource>> exact;
  if (n <= 20000) {
    NeighbourhoodOptions every = near;
    every.query.exact = true;
    every.max_shapes = n;
    auto all = LibrarySource::open(store, model, every, 0);
    if (!report(all.status(), "exact source")) return false;
    exact = std::move(*all);
  }
  const int groups = 3;
  double scan_time = 0, scan_model_time = 0, group_time = 0, exact_time = 0;
  int scans_seen = 0, scan_right = 0, scan_same = 0, right = 0, right_exact = 0, same_functions = 0, same_donor = 0;
  std::size_t shapes = 0;
  for (int g = 0; g < groups; ++g) {
    std::vector<ShapeFeatures> scans;
    std::vector<int> truth;
    for (int f = 1; f < setup.functions; ++f) {
      scans.push_back(synth::synthetic_shape_features(styles + 1 + g, f, setup.options(), 7));
      truth.push_back(static_cast<int>(std::find(model.metric.function_names.begin(), model.metric.function_names.end(), "f" + std::to_string(f)) -
                                       model.metric.function_names.begin()));
    }
    std::vector<std::string> scan_functions;
    for (std::size_t i = 0; i < scans.size(); ++i) {  // what each scan costs as it arrives, and its own label
      const ShapeFeatures& f = scans[i];
      const auto start = Clock::now();
      auto m = (*source)->model_for(std::span<const ShapeFeatures>(&f, 1), ModelUse::kClassify);
      if (!report(m.status(), "scan neighbourhood")) return false;
      scan_model_time += seconds_since(start);
      auto c = classify(**m, f);
      if (!report(c.status(), "scan classify")) return false;
      scan_time += seconds_since(start);
      shapes += (*m)->size();
      ++scans_seen;
      const std::string& function = (*m)->function_names[static_cast<std::size_t>(c->function)];
      scan_right += function == "f" + std::to_string(i + 1);
      scan_functions.push_back(function);
    }
    // Against every shape, after the scans' own timings (its models hold the whole library).
    for (std::size_t i = 0; exact && i < scans.size(); ++i) {
      auto x = (*exact)->model_for(std::span<const ShapeFeatures>(&scans[i], 1), ModelUse::kClassify);
      if (!report(x.status(), "exact scan")) return false;
      auto xc = classify(**x, scans[i]);
      if (!report(xc.status(), "exact scan classify")) return false;
      scan_same += (*x)->function_names[static_cast<std::size_t>(xc->function)] == scan_functions[i];
    }
    auto d = decide(**source, scans);
    if (!report(d.status(), "group decision")) return false;
    group_time += d->seconds;
    for (std::size_t i = 0; i < truth.size(); ++i) right += d->functions[i] == truth[i];
    if (exact) {
      auto x = decide(**exact, scans);
      if (!report(x.status(), "exact group decision")) return false;
      exact_time += x->seconds;
      for (std::size_t i = 0; i < truth.size(); ++i) right_exact += x->functions[i] == truth[i], same_functions += x->functions[i] == d->functions[i];
      same_donor += x->donor == d->donor;
    }
  }
  const int members = groups * (setup.functions - 1);
  std::printf("    group     source opened in %.3f s; per scan %.3f s (its model %.3f s: %.0f shapes), its function right %d/%d%s; "
              "per group of %d %.3f s, functions right %d/%d\n",
              open_time, scan_time / scans_seen, scan_model_time / scans_seen, static_cast<double>(shapes) / scans_seen, scan_right, scans_seen,
              exact ? (", the exact scan's " + std::to_string(scan_same) + "/" + std::to_string(scans_seen)).c_str() : "", setup.functions - 1,
              group_time / groups, right, members);
  if (exact) {
    std::printf("    group     exact (every shape): per group %.3f s, functions right %d/%d; the same function %d/%d, the same first donor %d/%d\n",
                exact_time / groups, right_exact, members, same_functions, members, same_donor, groups);
  }
  if (drop_caches()) {
    auto cold = open_learned(setup, db);
    if (!cold) return false;
    const auto start = Clock::now();
    const std::shared_ptr<const LibraryStore> cold_store(std::move(cold->store));
    auto s2 = library_model_source(cold_store, cold->model, LibraryLearningOptions{}.max_pairs, near, setup.threads);
    if (!report(s2.status(), "library source (cold)")) return false;
    std::vector<ShapeFeatures> scans;
    for (int f = 1; f < setup.functions; ++f) scans.push_back(synth::synthetic_shape_features(styles + 9, f, setup.options(), 7));
    auto d = decide(**s2, scans);
    if (!report(d.status(), "group decision (cold)")) return false;
    std::printf("    group     cold (page cache dropped, the library opened again): %.3f s\n", seconds_since(start));
  }
  return true;
}

/// Sampled against every pair at one size: weight error per metric, top-10 overlap.
bool sampling_error(const Setup& setup, std::size_t n, const std::filesystem::path& db) {
  auto store = io::SqliteLibrary::open(db, io::LibraryAccess::kReadOnly);
  if (!report(store.status(), "open")) return false;
  const std::size_t all = n * (n - 1) / 2;
  auto start = Clock::now();
  auto full = learn(setup, **store, all);
  if (!report(full.status(), "learn (every pair)")) return false;
  std::printf("    every pair: %zu pairs, %.1f s\n", full->learning.pairs, seconds_since(start));
  const int style = static_cast<int>(n / static_cast<std::size_t>(setup.functions)) + 1;
  const std::vector<ShapeFeatures> patient = patient_features(setup, style);
  auto full_top = replace_from_library(**store, *full, patient, patient_functions(setup), "f0", ReplacementStrategy::kWeighted, 10,
                                       {.threads = setup.threads});
  if (!report(full_top.status(), "replace (every pair)")) return false;
  for (std::size_t max_pairs : {LibraryLearningOptions{}.max_pairs, std::size_t{20000}, std::size_t{8000}}) {
    start = Clock::now();
    auto sampled = learn(setup, **store, max_pairs);
    if (!report(sampled.status(), "learn (sampled)")) return false;
    const double t = seconds_since(start);
    const Eigen::VectorXd& a = full->metric.weights.weight;
    const Eigen::VectorXd& b = sampled->metric.weights.weight;
    const double max_rel = ((b - a).cwiseAbs().array() / a.cwiseAbs().array().max(1e-300)).maxCoeff();
    const double rel_norm = (b - a).norm() / a.norm();
    auto top = replace_from_library(**store, *sampled, patient, patient_functions(setup), "f0", ReplacementStrategy::kWeighted, 10,
                                    {.threads = setup.threads});
    if (!report(top.status(), "replace (sampled)")) return false;
    int common = 0;
    for (const LibraryCandidate& x : *top) {
      for (const LibraryCandidate& y : *full_top) common += x.style == y.style;
    }
    std::printf("    bound %zu pairs: sample %zu shapes of %zu styles, %zu pairs, %.1f s; weights: max rel. error %.2f %%, ‖Δw‖/‖w‖ %.2f %%; "
                "top-10 in common %d, same first %s\n",
                max_pairs, sampled->learning.sample_shapes, sampled->learning.sample_styles, sampled->learning.pairs, t, 100 * max_rel,
                100 * rel_norm, common, top->front().style == full_top->front().style ? "yes" : "no");
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  const char* usage = "usage: bench_library DIR [--sizes N,N,...] [--functions F] [--patient P] [--descriptors outline|3d|all|spectral] [--threads T] [--queries Q] [--probes P] [--phases replace,classify,indexed,group] [--settings PxC,...] [--first-query K]";
  bench::answer_help(argc, argv, usage);
  const char* dir = bench::positional(argc, argv, 1, nullptr, usage);
  if (dir == nullptr) bench::refuse(usage);
  Setup setup;
  setup.dir = dir;
  for (int i = 2; i + 1 < argc; i += 2) {
    const std::string flag = argv[i], value = argv[i + 1];
    if (flag == "--sizes") {
      setup.sizes.clear();
      std::stringstream ss(value);
      for (std::string part; std::getline(ss, part, ',');) setup.sizes.push_back(std::stoul(part));
    } else if (flag == "--functions") {
      setup.functions = std::stoi(value);
    } else if (flag == "--patient") {
      setup.patient = std::stoi(value);
    } else if (flag == "--reuse") {
      setup.reuse = value == "1";
    } else if (flag == "--phases") {
      setup.phases = value;
    } else if (flag == "--probes") {
      setup.probes = std::stoul(value);
    } else if (flag == "--settings") {
      std::stringstream ss(value);
      for (std::string part; std::getline(ss, part, ',');) {
        const auto x = part.find('x');
        if (x == std::string::npos) bench::refuse(usage);
        setup.settings.emplace_back(std::stoul(part.substr(0, x)), std::stoul(part.substr(x + 1)));
      }
    } else if (flag == "--first-query") {
      setup.first_query = std::max(0, std::stoi(value));
    } else if (flag == "--queries") {
      setup.queries = std::max(0, std::stoi(value));
    } else if (flag == "--threads") {
      setup.threads = static_cast<unsigned>(std::stoul(value));
    } else if (flag == "--descriptors") {
      auto set = parse_metric_set(value);
      if (!set.ok()) return report(set.status(), "--descriptors") ? 0 : 2;
      setup.metrics = *set;
    } else {
      std::fprintf(stderr, "bench_library: unknown flag %s\n", flag.c_str());
      return 2;
    }
  }
  std::filesystem::create_directories(setup.dir);
  std::printf("synthesized features (no meshes), %d functions, descriptors %s, patient of %d, %u threads\n", setup.functions,
              metric_set_name(setup.metrics), setup.patient, setup.threads);
  for (std::size_t n : setup.sizes) {
    const std::filesystem::path db = setup.dir / ("library_" + std::to_string(n) + ".db");
    std::printf("n = %zu (%zu styles)\n", n, n / static_cast<std::size_t>(setup.functions));
    const bool rebuild = !setup.reuse || !std::filesystem::exists(db);
    if (rebuild && !in_child("store", [&] { return ingest(setup, n, db); })) return 1;
    const bool learned = !rebuild || in_child("learn", [&] {
      auto store = io::SqliteLibrary::open(db, io::LibraryAccess::kReadWrite);
      if (!report(store.status(), "open")) return false;
      const auto start = Clock::now();
      auto model = learn(setup, **store, LibraryLearningOptions{}.max_pairs);
      if (!report(model.status(), "learn") || !report(save_library_model(**store, *model), "save")) return false;
      std::printf("    learn     %.1f s, %s: %zu shapes of %zu styles, %zu pairs\n", seconds_since(start),
                  model->learning.sampled ? "sampled" : "every pair", model->learning.sample_shapes, model->learning.sample_styles,
                  model->learning.pairs);
      const auto indexing = Clock::now();
      auto index = build_library_index(**store, *model);
      if (!report(index.status(), "index")) return false;
      std::printf("    index     %.1f s: %zu entries in %zu lists, %d dimensions (sample %zu); file now %.0f MB\n", seconds_since(indexing),
                  index->entries, index->lists, index->dimensions, index->sample,
                  static_cast<double>(std::filesystem::file_size(db)) / 1e6);
      return true;
    });
    if (!learned) return 1;
    if (setup.runs("replace") && !in_child("replace", [&] { return query(setup, n, db); })) return 1;
    if (setup.runs("classify") && !in_child("classify", [&] { return classify_one(setup, n, db); })) return 1;
    if (setup.runs("indexed") && !in_child("indexed", [&] { return classify_indexed(setup, n, db); })) return 1;
    if (setup.runs("group") && !in_child("group", [&] { return group_decisions(setup, n, db); })) return 1;
    if (n == setup.sizes.front() && n <= 2000 && !in_child("sampling", [&] { return sampling_error(setup, n, db); })) return 1;
  }
  return 0;
}
