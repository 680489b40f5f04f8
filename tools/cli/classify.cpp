// `turnstyle classify --model MODEL MESH... [--threads N] [--quiet] [--json]`: independent
// style/function labels with their likelihoods (§7.2.1). `--library DB [--descriptors D]
// [--spectral]` instead of --model: against a library's shapes, streamed, with the weights
// `library learn` kept (library_model.h); `--function F[,F…]` reads only those functions'
// shapes (the query is known to be one of them). With the library's signature index (built by
// `library learn`) a query compares the `--candidates N` (1024) shapes nearest in signature
// space among `--probes N` lists; `--exact` compares every shape.
#include <iostream>
#include <sstream>

#include "cli.h"
#include "results_json.h"

namespace turnstyle::cli {

namespace {

/// One query's JSON entry, and its text line when the output is text.
nlohmann::json result_json(const std::string& path, const Classification& c, const std::vector<std::string>& style_names,
                           const std::vector<std::string>& function_names, bool text) {
  nlohmann::json r = json::classification(path, c, style_names, function_names);
  auto by = [](bool neighbour) { return neighbour ? " (nearest neighbour)" : ""; };
  if (text) {
    std::cout << path << ": style " << r["style"].get<std::string>() << by(c.likelihoods.style_by_neighbour) << ", function "
              << r["function"].get<std::string>() << by(c.likelihoods.function_by_neighbour) << '\n';
  }
  return r;
}

}  // namespace

int cmd_classify(const std::vector<std::string>& argv) {
  auto args = parse_args(argv, {"--model", "--library", "--descriptors", "--function", "--threads", "--candidates", "--probes"},
                         {"--spectral", "--quiet", "--json", "--exact"});
  if (!args.ok()) return usage_error(args.status().message());
  if (!args->value("--model") == !args->value("--library") || args->positional.empty()) {
    return usage_error("classify needs --model MODEL or --library DB, and at least one MESH");
  }
  if (args->value("--function") && !args->value("--library")) return usage_error("classify --function is a prefilter of --library");
  std::vector<std::string> prefilter;  // --function F[,F...]
  if (auto list = args->value("--function")) {
    std::stringstream ss(*list);
    for (std::string f; std::getline(ss, f, ',');) prefilter.push_back(f);
  }
  auto threads = threads_flag(*args);
  if (!threads.ok()) return fail(threads.status());
  auto query_options = library_query_flags(*args, *threads);
  if (!query_options.ok()) return usage_error(query_options.status().message());
  if (!args->value("--library") && (args->has("--exact") || args->value("--candidates") || args->value("--probes"))) {
    return usage_error("classify --exact, --candidates and --probes are for --library");
  }
  auto target = load_query_target(*args);
  if (!target.ok()) return fail(target.status());
  const std::optional<Model>& model = target->model;
  const std::optional<LearnedLibrary>& library = target->library;
  const FeatureOptions& options = target->metric().features;
  std::vector<io::ManifestEntry> entries;
  for (const std::string& p : args->positional) entries.push_back({p, p, "", "", 0});
  auto features = manifest_features(entries, options, *threads, args->has("--quiet"));
  if (!features.ok()) return fail(features.status());
  const bool text = !args->has("--json");
  nlohmann::json results = nlohmann::json::array();
  for (std::size_t i = 0; i < entries.size(); ++i) {
    if (model) {
      auto c = classify(*model, (*features)[i]);
      if (!c.ok()) return fail(c.status().with_context(entries[i].path));
      results.push_back(result_json(entries[i].path, *c, model->style_names, model->function_names, text));
    } else {
      auto c = classify_in_library(*library->store, library->model, (*features)[i], *query_options, prefilter);
      if (!c.ok()) return fail(c.status().with_context(entries[i].path));
      nlohmann::json r = result_json(entries[i].path, c->classification, c->style_names, c->function_names, text);
      r["nearest"] = {{"id", c->nearest_id}, {"source", c->nearest_source}};
      r["search"] = json::library_search(c->search);
      if (text && !args->has("--quiet")) std::cerr << json::library_search_line(c->search) << '\n';
      results.push_back(std::move(r));
    }
  }
  const LabelMetric& label_metric = model ? model->label_metric : library->model.metric.label_metric;
  if (!text) print_json({{"version", 1}, {"label_metric", json::label_metric(label_metric)}, {"results", results}});
  if (text && !args->has("--quiet")) std::cerr << json::label_metric_line(label_metric) << '\n';
  return 0;
}

}  // namespace turnstyle::cli
