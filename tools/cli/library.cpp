// `turnstyle library add|learn|info|remove|export` — the shape library in SQLite (issue 21), and
// `train --library DB` (train.cpp) from it.
//   library add DB INPUT... [--descriptors outline|3d|all|spectral] [--spectral] [--threads N] [--shard I/N] [--quiet] [--json]
//   library merge DB SHARD_DB... [--json]
//   library learn DB [--descriptors outline|3d|all|spectral] [--spectral] [--outline height|height+width] [--max-pairs N] [--threads N] [--no-index] [--json]
//   library info DB [--json]
//   library remove DB SOURCE...
//   library export DB MANIFEST
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <map>
#include <mutex>
#include <optional>

#include "cli.h"
#include "results_json.h"
#include "turnstyle/base/checksum.h"
#include "turnstyle/store/library_index.h"
#include "turnstyle/base/limits.h"
#include "turnstyle/base/parallel.h"
#include "turnstyle/bridge/journal.h"
#include "turnstyle/io/mesh_io.h"
#include "turnstyle/io/sqlite_library.h"
#include "turnstyle/pipeline/processor.h"
#include "turnstyle/shape/feature_blob.h"

namespace turnstyle::cli {
namespace {

/// One input shape of `library add`: a manifest row (a file) or a journal's scan (a payload).
struct Input {
  std::string source;  ///< what the library records: the file's absolute path, or JOURNAL#scan_id
  std::filesystem::path file;
  std::vector<std::uint8_t> payload;
  std::string style, function;
};

/// The inputs of one argument: a manifest (.csv) or a journal.
Result<std::vector<Input>> inputs_of(const std::string& arg) {
  std::vector<Input> out;
  if (std::filesystem::path(arg).extension() == ".csv") {
    TS_ASSIGN_OR_RETURN(std::vector<io::ManifestEntry> entries, io::read_manifest(arg));
    for (io::ManifestEntry& e : entries) out.push_back({io::library_source(e.file), e.file, {}, e.style, e.function});
    return out;
  }
  auto journal = bridge::read_journal(arg);
  if (!journal.ok()) return journal.status().with_context(arg + " (neither a manifest .csv nor a journal)");
  for (const std::string& p : journal->problems) std::cerr << "turnstyle: " << arg << ": " << p << '\n';
  const std::string name = io::library_source(arg);
  for (bridge::JournalRecord& r : journal->records) out.push_back({name + "#" + std::to_string(r.scan_id), {}, std::move(r.payload), "", ""});
  return out;
}

/// Which contiguous block of the inputs one `library add --shard I/N` takes: [n·I/N, n·(I+1)/N).
/// N runs with I = 0…N−1 (a Slurm job array's task ids) take every input once, and merging
/// their libraries in shard order gives the library one run over all inputs gives.
struct Shard {
  std::size_t index = 0, count = 1;
  std::pair<std::size_t, std::size_t> range(std::size_t n) const { return {n * index / count, n * (index + 1) / count}; }
};

/// --shard I/N with 0 ≤ I < N ≤ 100000; one shard of all inputs when absent.
Result<Shard> shard_flag(const Args& args) {
  const std::optional<std::string> flag = args.value("--shard");
  if (!flag) return Shard{};
  const std::string& text = *flag;
  const auto slash = text.find('/');
  auto number = [](std::string_view digits) -> std::optional<std::size_t> {
    if (digits.empty() || digits.size() > 6 || !std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; })) {
      return std::nullopt;
    }
    return static_cast<std::size_t>(std::stoul(std::string(digits)));
  };
  const auto index = slash == std::string::npos ? std::nullopt : number(std::string_view(text).substr(0, slash));
  const auto count = slash == std::string::npos ? std::nullopt : number(std::string_view(text).substr(slash + 1));
  if (!index || !count || *count == 0 || *count > 100000 || *index >= *count) {
    return Status(ErrorCode::kInvalidArgument, "--shard needs I/N with 0 <= I < N <= 100000, not '" + text + "'");
  }
  return Shard{*index, *count};
}

int library_add(const Args& args) {
  if (args.positional.size() < 2) return usage_error("library add needs DB and at least one MANIFEST or JOURNAL");
  auto choice = metric_flags(args);
  if (!choice.ok()) return fail(choice.status());
  auto threads = threads_flag(args);
  if (!threads.ok()) return fail(threads.status());
  auto shard = shard_flag(args);
  if (!shard.ok()) return usage_error(shard.status().message());
  std::vector<Input> inputs;
  for (std::size_t i = 1; i < args.positional.size(); ++i) {
    auto more = inputs_of(args.positional[i]);
    if (!more.ok()) return fail(more.status());
    for (Input& in : *more) inputs.push_back(std::move(in));
  }
  const std::size_t all_inputs = inputs.size();
  if (shard->count > 1) {
    const auto [begin, end] = shard->range(inputs.size());
    inputs.erase(inputs.begin() + static_cast<std::ptrdiff_t>(end), inputs.end());
    inputs.erase(inputs.begin(), inputs.begin() + static_cast<std::ptrdiff_t>(begin));
  }
  auto store = io::SqliteLibrary::open(args.positional[0], io::LibraryAccess::kCreate);
  if (!store.ok()) return fail(store.status());
  const FeatureOptions options = choice->options;
  FeatureOptions per_shape = options;
  per_shape.threads = 1;  // parallel over inputs instead
  const Processor processor(per_shape);
  const bool quiet = args.has("--quiet");
  LibraryIndexer indexer(**store);  // a learned library's signature indexes take each new shape

  // Each input on a worker: hash, skip when stored, features. Results are stored in input
  // order (ids follow the inputs, as a manifest's order does in a model), each in its own
  // transaction as soon as every earlier input is done; at most a few wait (tasks are handed
  // out in order). The store is used by one thread at a time. A failing input is reported and
  // the others go on.
  struct Done {
    Result<std::optional<LibraryShape>> shape = Status(ErrorCode::kInternal, "not computed");  ///< nullopt: stored already
  };
  std::mutex store_mutex;
  std::map<std::size_t, Done> waiting;
  std::size_t next_to_store = 0, added = 0, skipped = 0;
  std::vector<std::pair<std::string, std::string>> failed;  // source, error
  Progress progress("library add", inputs.size(), quiet);
  const Limits limits;
  auto store_ready = [&] {  // under store_mutex
    for (auto it = waiting.find(next_to_store); it != waiting.end(); it = waiting.find(++next_to_store)) {
      Result<std::optional<LibraryShape>>& r = it->second.shape;
      Status s = r.status();
      bool stored = false;
      if (s.ok() && r->has_value()) {
        auto id = (*store)->find((*r)->sha256, options);  // the same input twice in this run
        if (!id.ok()) {
          s = id.status();
        } else if (*id == 0) {
          s = indexer.annotate(**r);
          if (s.ok()) s = (*store)->add(**r).status();
          stored = s.ok();
        }
      }
      if (!s.ok()) {
        failed.emplace_back(inputs[next_to_store].source, s.to_string());
      } else {
        ++(stored ? added : skipped);
      }
      waiting.erase(it);
    }
  };
  (void)parallel_for(inputs.size(), *threads, [&](std::size_t i) -> Status {
    Input& in = inputs[i];
    auto compute = [&]() -> Result<std::optional<LibraryShape>> {
      std::vector<std::uint8_t> bytes;
      if (!in.file.empty()) {
        TS_ASSIGN_OR_RETURN(bytes, io::read_file_bytes(in.file, limits.max_input_bytes));
      }
      const std::string sha = hex_digest(sha256(in.file.empty() ? in.payload : bytes));
      {
        std::lock_guard<std::mutex> lock(store_mutex);
        TS_ASSIGN_OR_RETURN(std::int64_t id, (*store)->find(sha, options));
        if (id != 0) return std::optional<LibraryShape>();
      }
      // A file is read as train reads it (a .gltf may use buffers beside it); its hash is of
      // the file itself.
      auto mesh = in.file.empty() ? io::decode_mesh(in.payload) : io::read_mesh(in.file);
      if (!mesh.ok()) return mesh.status();
      TS_ASSIGN_OR_RETURN(ShapeFeatures features, processor.features(mesh->mesh));
      return std::optional<LibraryShape>(LibraryShape{0, in.source, sha, in.style, in.function, options, std::move(features)});
    };
    Done done{compute()};
    in.payload = {};
    {
      std::lock_guard<std::mutex> lock(store_mutex);
      waiting.emplace(i, std::move(done));
      store_ready();
    }
    progress.tick();
    return Status();
  });
  progress.done();
  for (const auto& [source, error] : failed) std::cerr << "turnstyle: " << source << ": " << error << '\n';
  if (args.has("--json")) {
    nlohmann::json errors = nlohmann::json::array();
    for (const auto& [source, error] : failed) errors.push_back({{"source", source}, {"error", error}});
    nlohmann::json out = {{"version", 1}, {"library", args.positional[0]}, {"inputs", inputs.size()}, {"added", added}, {"skipped", skipped},
                          {"failed", errors}, {"options", feature_options_key(options)}};
    if (shard->count > 1) out["shard"] = {{"index", shard->index}, {"count", shard->count}, {"all_inputs", all_inputs}};
    print_json(out);
  } else {
    std::cout << args.positional[0] << ": " << added << " added, " << skipped << " already stored, " << failed.size() << " failed of "
              << inputs.size() << " inputs";
    if (shard->count > 1) std::cout << " (shard " << shard->index << '/' << shard->count << " of " << all_inputs << ")";
    std::cout << '\n';
  }
  return failed.empty() ? 0 : 1;
}

int library_merge(const Args& args) {
  if (args.positional.size() < 3) return usage_error("library merge needs DB and at least one SHARD_DB");
  const std::string& target = args.positional[1];
  for (std::size_t i = 2; i < args.positional.size(); ++i) {
    std::error_code ec;
    if (std::filesystem::equivalent(target, args.positional[i], ec)) return usage_error("library merge: " + target + " into itself");
  }
  auto into = io::SqliteLibrary::open(target, io::LibraryAccess::kCreate);
  if (!into.ok()) return fail(into.status());
  // Shards in the order given, each to its end before the next, so that the ids keep the
  // shards' order; the first shard that cannot be read stops the merge (what is merged stays,
  // and a rerun skips it).
  nlohmann::json shards = nlohmann::json::array();
  LibraryMergeCounts total;
  for (std::size_t i = 2; i < args.positional.size(); ++i) {
    const std::string& name = args.positional[i];
    auto from = io::SqliteLibrary::open(name, io::LibraryAccess::kReadOnly, io::IntegrityCheck::kOnRead);
    if (!from.ok()) return fail(from.status());
    LibraryIndexer indexer(**into);
    auto counts = merge_library(**from, **into, 256, [&](LibraryShape& shape) { return indexer.annotate(shape); });
    if (!counts.ok()) return fail(counts.status().with_context(name));
    total.added += counts->added;
    total.skipped += counts->skipped;
    shards.push_back({{"library", name}, {"added", counts->added}, {"skipped", counts->skipped}});
    if (!args.has("--json")) std::cout << name << ": " << counts->added << " added, " << counts->skipped << " already stored\n";
  }
  if (args.has("--json")) {
    print_json({{"version", 1}, {"library", target}, {"shards", shards}, {"added", total.added}, {"skipped", total.skipped}});
  } else {
    std::cout << target << ": " << total.added << " added from " << shards.size()
              << " libraries (run library learn again: the merged shapes are in its signature indexes, but the model was learned without them)\n";
  }
  return 0;
}

int library_info(const Args& args) {
  if (args.positional.size() != 2) return usage_error("library info needs DB");
  auto store = io::SqliteLibrary::open(args.positional[1], io::LibraryAccess::kReadOnly);
  if (!store.ok()) return fail(store.status());
  auto summary = summarize(**store);
  if (!summary.ok()) return fail(summary.status());
  std::error_code ec;
  const auto bytes = std::filesystem::file_size(args.positional[1], ec);
  std::vector<std::string> keys;
  for (const auto& [key, n] : summary->by_options) keys.push_back(key);
  auto indexes = describe_library_indexes(**store, keys);
  if (!indexes.ok()) return fail(indexes.status());
  if (args.has("--json")) {
    nlohmann::json out = json::library_summary(args.positional[1], (*store)->schema_version(), ec ? 0 : bytes, *summary);
    out["indexes"] = json::library_indexes(*indexes);
    print_json(out);
    return 0;
  }
  std::cout << args.positional[1] << ": " << summary->shapes << " shapes, schema " << (*store)->schema_version() << ", "
            << (ec ? 0 : bytes) << " bytes\n";
  auto line = [](const char* title, const std::map<std::string, std::size_t>& counts) {
    std::cout << "  " << title << ":";
    for (const auto& [name, n] : counts) std::cout << ' ' << (name.empty() ? "(unknown)" : name) << ' ' << n;
    std::cout << '\n';
  };
  line("styles", summary->by_style);
  line("functions", summary->by_function);
  for (const auto& [key, n] : summary->by_options) std::cout << "  feature options " << key << ": " << n << " shapes\n";
  for (const LibraryIndexReport& r : *indexes) {
    std::cout << "  " << r.name << ": " << r.entries << " shapes in " << r.lists << " lists, " << r.dimensions << " dimensions"
              << (r.stale ? " (stale: the model was learned again since; run library learn)" : "") << '\n';
  }
  return 0;
}

int library_learn(const Args& args) {
  if (args.positional.size() != 2) return usage_error("library learn needs DB");
  auto choice = metric_flags(args);
  if (!choice.ok()) return fail(choice.status());
  auto threads = threads_flag(args);
  if (!threads.ok()) return fail(threads.status());
  const LibraryLearningOptions defaults;
  auto max_pairs = count_flag(args, "--max-pairs", 10, 1L << 40, static_cast<long>(defaults.max_pairs));
  if (!max_pairs.ok()) return usage_error(max_pairs.status().message());
  auto store = io::SqliteLibrary::open(args.positional[1], io::LibraryAccess::kReadWrite);
  if (!store.ok()) return fail(store.status());
  LibraryLearningOptions options;
  options.model = {.metrics = choice->set, .threads = *threads, .outline = choice->outline};
  options.max_pairs = static_cast<std::size_t>(*max_pairs);
  auto model = learn_library_model(**store, choice->options, options);
  if (!model.ok()) return fail(model.status().with_context(args.positional[1]));
  if (Status s = save_library_model(**store, *model); !s.ok()) return fail(s);
  std::optional<LibraryIndexSummary> index;
  if (!args.has("--no-index")) {
    auto built = build_library_index(**store, *model);
    if (!built.ok()) return fail(built.status().with_context(args.positional[1] + ": the signature index"));
    index = *built;
  }
  const Model& m = model->metric;
  const LibraryLearning& l = model->learning;
  if (args.has("--json")) {
    nlohmann::json out = json::learned(args.positional[1], *model);
    out["index"] = json::index_summary(index);
    print_json(out);
    return 0;
  }
  std::cout << args.positional[1] << ": learned " << metric_set_name(m.metric_set) << " from " << l.library_shapes << " shapes ("
            << (l.sampled ? "a sample of " + std::to_string(l.sample_shapes) + " shapes of " + std::to_string(l.sample_styles) + " styles"
                          : std::string("every pair"))
            << ", " << l.pairs << " pairs), " << m.style_names.size() << " styles, " << m.function_names.size() << " functions\n"
            << json::label_metric_line(m.label_metric) << '\n';
  if (index) {
    std::cout << "signature index: " << index->entries << " shapes in " << index->lists << " lists, " << index->dimensions << " dimensions\n";
  }
  return 0;
}

int library_remove(const Args& args) {
  if (args.positional.size() < 3) return usage_error("library remove needs DB and at least one SOURCE");
  auto store = io::SqliteLibrary::open(args.positional[1], io::LibraryAccess::kReadWrite);
  if (!store.ok()) return fail(store.status());
  int rc = 0;
  for (std::size_t i = 2; i < args.positional.size(); ++i) {
    // A source as stored, or a path to a file that resolves to one.
    std::string source = args.positional[i];
    if (source.find('#') == std::string::npos && std::filesystem::exists(source)) source = io::library_source(source);
    auto removed = (*store)->remove_source(source);
    if (!removed.ok()) return fail(removed.status());
    std::cout << source << ": " << *removed << " removed\n";
    if (*removed == 0) rc = 1;
  }
  if (rc != 0) std::cerr << "turnstyle: some sources matched no stored shape\n";
  return rc;
}

int library_export(const Args& args) {
  if (args.positional.size() != 3) return usage_error("library export needs DB and MANIFEST");
  auto store = io::SqliteLibrary::open(args.positional[1], io::LibraryAccess::kReadOnly);
  if (!store.ok()) return fail(store.status());
  std::vector<io::ManifestEntry> entries;
  std::size_t not_files = 0;
  const Status s = (*store)->for_each([&](const LibraryShape& shape) {
    if (shape.source.find('#') != std::string::npos && !std::filesystem::exists(shape.source)) {
      ++not_files;  // a journal's scan: no file to list
      return Status();
    }
    entries.push_back({shape.source, shape.source, shape.style, shape.function, 0});
    return Status();
  });
  if (!s.ok()) return fail(s);
  const std::string text = io::format_manifest(entries);
  if (Status w = io::write_file_bytes(args.positional[2], std::span(reinterpret_cast<const std::uint8_t*>(text.data()), text.size())); !w.ok()) {
    return fail(w);
  }
  std::cout << args.positional[2] << ": " << entries.size() << " shapes";
  if (not_files > 0) std::cout << " (" << not_files << " scans of journals left out: they have no file)";
  std::cout << '\n';
  return 0;
}

}  // namespace

int cmd_library(const std::vector<std::string>& argv) {
  auto args = parse_args(argv, {"--descriptors", "--outline", "--threads", "--max-pairs", "--shard"}, {"--spectral", "--quiet", "--json", "--no-index"});
  if (!args.ok()) return usage_error(args.status().message());
  if (args->positional.empty()) return usage_error("library needs add, merge, learn, info, remove or export");
  const std::string& what = args->positional[0];
  if (what == "add") {
    Args rest = *args;
    rest.positional.erase(rest.positional.begin());
    return library_add(rest);
  }
  if (what == "merge") return library_merge(*args);
  if (what == "learn") return library_learn(*args);
  if (what == "info") return library_info(*args);
  if (what == "remove") return library_remove(*args);
  if (what == "export") return library_export(*args);
  return usage_error("library: unknown subcommand '" + what + "' (add, merge, learn, info, remove, export)");
}

}  // namespace turnstyle::cli
