// `turnstyle classify --model MODEL MESH... [--threads N] [--quiet] [--json]`: independent
// style/function labels with their likelihoods (§7.2.1).
#include <iostream>

#include "cli.h"

namespace turnstyle::cli {

int cmd_classify(const std::vector<std::string>& argv) {
  auto args = parse_args(argv, {"--model", "--threads"}, {"--quiet", "--json"});
  if (!args.ok()) return usage_error(args.status().message());
  if (!args->value("--model") || args->positional.empty()) return usage_error("classify needs --model MODEL and at least one MESH");
  auto threads = threads_flag(*args);
  if (!threads.ok()) return fail(threads.status());
  auto model = load_model(*args->value("--model"));
  if (!model.ok()) return fail(model.status());
  std::vector<io::ManifestEntry> entries;
  for (const std::string& p : args->positional) entries.push_back({p, p, "", "", 0});
  auto features = manifest_features(entries, model->features, *threads, args->has("--quiet"));
  if (!features.ok()) return fail(features.status());
  nlohmann::json results = nlohmann::json::array();
  for (std::size_t i = 0; i < entries.size(); ++i) {
    auto c = classify(*model, (*features)[i]);
    if (!c.ok()) return fail(c.status().with_context(entries[i].path));
    nlohmann::json styles = nlohmann::json::object(), functions = nlohmann::json::object();
    for (std::size_t s = 0; s < model->style_names.size(); ++s) {
      if (c->likelihoods.style_determined[s]) styles[model->style_names[s]] = c->likelihoods.style(static_cast<Eigen::Index>(s));
    }
    for (std::size_t f = 0; f < model->function_names.size(); ++f) {
      if (c->likelihoods.function_determined[f]) functions[model->function_names[f]] = c->likelihoods.function(static_cast<Eigen::Index>(f));
    }
    const std::string style = c->style >= 0 ? model->style_names[static_cast<std::size_t>(c->style)] : "";
    const std::string function = c->function >= 0 ? model->function_names[static_cast<std::size_t>(c->function)] : "";
    results.push_back({{"path", entries[i].path},
                       {"style", style},
                       {"function", function},
                       {"style_by", label_source(c->likelihoods.style_by_neighbour)},
                       {"function_by", label_source(c->likelihoods.function_by_neighbour)},
                       {"style_likelihoods", styles},
                       {"function_likelihoods", functions}});
    auto by = [](bool neighbour) { return neighbour ? " (nearest neighbour)" : ""; };
    if (!args->has("--json")) {
      std::cout << entries[i].path << ": style " << style << by(c->likelihoods.style_by_neighbour) << ", function " << function
                << by(c->likelihoods.function_by_neighbour) << '\n';
    }
  }
  if (args->has("--json")) print_json({{"version", 1}, {"results", results}});
  return 0;
}

}  // namespace turnstyle::cli
