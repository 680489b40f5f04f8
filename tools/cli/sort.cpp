// `turnstyle sort --model MODEL|--library DB MANIFEST [--multistep] [--threads N] [--quiet] [--json]`:
// labels under the uniqueness constraint (§7.2.2), the model's shapes as the training set (an
// indexed library's: those of its styles nearest to the batch, library_neighbourhood.h).
// A label given in the manifest restricts that shape; a row with both labels joins the
// training set.
#include <iostream>

#include "cli.h"
#include "results_json.h"

namespace turnstyle::cli {

int cmd_sort(const std::vector<std::string>& argv) {
  std::vector<std::string> with_value = kHeldModelFlags;
  with_value.push_back("--threads");
  auto args = parse_args(argv, with_value, {"--multistep", "--quiet", "--json", "--spectral"});
  if (!args.ok()) return usage_error(args.status().message());
  if (!args->value("--model") == !args->value("--library") || args->positional.size() != 1) {
    return usage_error("sort needs --model MODEL or --library DB, and one MANIFEST");
  }
  auto threads = threads_flag(*args);
  if (!threads.ok()) return fail(threads.status());
  auto source = model_source(*args, *threads);
  if (!source.ok()) return fail(source.status());
  const Model& metric = (*source)->metric();
  auto entries = io::read_manifest(args->positional[0]);
  if (!entries.ok()) return fail(entries.status());
  std::vector<std::string> styles, functions;
  for (const io::ManifestEntry& e : *entries) {
    // Checked here for the line number (sort_with_model names the query).
    if (auto f = metric.function_id(e.function); !f.ok()) return fail(f.status().with_context("manifest line " + std::to_string(e.line)));
    styles.push_back(e.style);
    functions.push_back(e.function);
  }
  auto features = manifest_features(*entries, metric.features, *threads, args->has("--quiet"));
  if (!features.ok()) return fail(features.status());
  // The batch sorts with D_f between every shape: a model file or a library held whole, or an
  // indexed library's styles nearest to the batch that fit in --max-pairs pairs.
  auto model = (*source)->model_for(*features, ModelUse::kPairwise);
  if (!model.ok()) return fail(model.status());
  auto sorted = sort_with_model(**model, *features, styles, functions, args->has("--multistep"), *threads);
  if (!sorted.ok()) return fail(sorted.status());
  std::vector<std::string> paths;
  for (const io::ManifestEntry& e : *entries) paths.push_back(e.path);
  nlohmann::json result =
      json::sort_result(paths, (*model)->size(), sorted->sorted, sorted->given, sorted->style_names, (*model)->function_names, args->has("--multistep"));
  result["label_metric"] = json::label_metric((*model)->label_metric);
  if (args->has("--json")) {
    print_json(result);
    return 0;
  }
  std::cerr << json::label_metric_line((*model)->label_metric) << '\n';
  auto by = [](const nlohmann::json& how) { return how == "nearest_neighbour" ? " (nearest neighbour)" : ""; };
  for (const nlohmann::json& a : result["assignments"]) {
    std::cout << a["path"].get<std::string>() << ": style " << a["style"].get<std::string>() << by(a["style_by"]) << ", function "
              << a["function"].get<std::string>() << by(a["function_by"]) << "  (cost " << a["cost"].get<double>() << ")\n";
  }
  return 0;
}

}  // namespace turnstyle::cli
