// `turnstyle replace --model MODEL --patient MANIFEST --missing FUNCTION
// [--strategy average|weighted|best] [--top N] [--threads N] [--quiet] [--json]`: the model's
// styles ranked as donors of the missing function for the patient's shapes (§7.3.2, §7.5.3).
// `--library DB [--descriptors D] [--spectral]` instead of --model: the library's styles,
// reading only the shapes of the patient's functions and the missing one (library_model.h);
// with the library's signature index only the styles of each patient shape's `--candidates N`
// (32) nearest shapes in signature space, among `--probes N` lists; `--exact` ranks every style.
#include <iostream>

#include "cli.h"
#include "results_json.h"

namespace turnstyle::cli {

int cmd_replace(const std::vector<std::string>& argv) {
  auto args = parse_args(argv, {"--model", "--library", "--descriptors", "--patient", "--missing", "--strategy", "--top", "--threads", "--candidates",
                                "--probes"},
                         {"--spectral", "--quiet", "--json", "--exact"});
  if (!args.ok()) return usage_error(args.status().message());
  if (!args->value("--model") == !args->value("--library") || !args->value("--patient") || !args->value("--missing") ||
      !args->positional.empty()) {
    return usage_error("replace needs --model MODEL or --library DB, --patient MANIFEST and --missing FUNCTION");
  }
  auto strategy = parse_strategy(args->value("--strategy").value_or("weighted").c_str());
  if (!strategy.ok()) return fail(strategy.status());
  auto top = count_flag(*args, "--top", 1, 1 << 20, 5);
  if (!top.ok()) return usage_error(top.status().message());
  auto threads = threads_flag(*args);
  if (!threads.ok()) return fail(threads.status());
  auto query_options = library_query_flags(*args, *threads);
  if (!query_options.ok()) return usage_error(query_options.status().message());
  if (!args->value("--library") && (args->has("--exact") || args->value("--candidates") || args->value("--probes"))) {
    return usage_error("replace --exact, --candidates and --probes are for --library");
  }
  auto target = load_query_target(*args);
  if (!target.ok()) return fail(target.status());
  const std::optional<Model>& model = target->model;
  const std::optional<LearnedLibrary>& library = target->library;
  // Function names are checked against the model's (a library's learned model for --library).
  const Model& names = target->metric();
  const std::string missing_name = *args->value("--missing");
  auto missing = names.function_id(missing_name);
  if (!missing.ok()) return fail(missing.status());
  auto entries = io::read_manifest(*args->value("--patient"));
  if (!entries.ok()) return fail(entries.status());
  std::vector<std::string> function_names;
  for (const io::ManifestEntry& e : *entries) {
    auto f = names.function_id(e.function);
    if (!f.ok()) return fail(f.status().with_context("patient manifest line " + std::to_string(e.line)));
    if (*f < 0) return fail(Status(ErrorCode::kInvalidArgument, "patient manifest line " + std::to_string(e.line) + ": the function label is required"));
    function_names.push_back(e.function);
  }
  auto features = manifest_features(*entries, names.features, *threads, args->has("--quiet"));
  if (!features.ok()) return fail(features.status());
  std::vector<LibraryCandidate> ranked;
  LibrarySearch search;
  if (model) {
    auto r = replace_from_model(*model, *features, function_names, missing_name, *strategy);
    if (!r.ok()) return fail(r.status());
    ranked = std::move(*r);
  } else {
    auto r = replace_from_library(*library->store, library->model, *features, function_names, missing_name, *strategy,
                                  static_cast<std::size_t>(*top), *query_options, &search);
    if (!r.ok()) return fail(r.status());
    ranked = std::move(*r);
  }
  if (ranked.empty()) {
    return fail(Status(ErrorCode::kNotFound, "replace: no style of the " + std::string(model ? "model" : "library") + " has a '" + missing_name +
                                                 "' together with one of the patient's functions, so no candidate can be ranked"));
  }
  nlohmann::json result = json::replacement(missing_name, *strategy, ranked, static_cast<std::size_t>(*top), library.has_value());
  if (library) {
    result["search"] = json::library_search(search);
    if (!args->has("--json") && !args->has("--quiet")) std::cerr << json::library_search_line(search) << '\n';
  }
  if (args->has("--json")) {
    print_json(result);
    return 0;
  }
  for (std::size_t i = 0; i < result["candidates"].size(); ++i) {
    const LibraryCandidate& c = ranked[i];
    std::cout << i + 1 << ". " << c.style << "  " << c.source << "  (score " << c.score << ")\n";
  }
  return 0;
}

}  // namespace turnstyle::cli
