// `turnstyle replace --model MODEL --patient MANIFEST --missing FUNCTION
// [--strategy average|weighted|best] [--top N] [--threads N] [--quiet] [--json]`: the model's
// styles ranked as donors of the missing function for the patient's shapes (§7.3.2, §7.5.3).
#include <iostream>

#include "cli.h"

namespace turnstyle::cli {

int cmd_replace(const std::vector<std::string>& argv) {
  auto args = parse_args(argv, {"--model", "--patient", "--missing", "--strategy", "--top", "--threads"}, {"--quiet", "--json"});
  if (!args.ok()) return usage_error(args.status().message());
  if (!args->value("--model") || !args->value("--patient") || !args->value("--missing") || !args->positional.empty()) {
    return usage_error("replace needs --model MODEL --patient MANIFEST --missing FUNCTION");
  }
  auto strategy = parse_strategy(args->value("--strategy").value_or("weighted").c_str());
  if (!strategy.ok()) return fail(strategy.status());
  auto top = count_flag(*args, "--top", 1, 1 << 20, 5);
  if (!top.ok()) return usage_error(top.status().message());
  auto threads = threads_flag(*args);
  if (!threads.ok()) return fail(threads.status());
  auto model = load_model(*args->value("--model"));
  if (!model.ok()) return fail(model.status());
  auto missing = model->function_id(*args->value("--missing"));
  if (!missing.ok()) return fail(missing.status());
  auto entries = io::read_manifest(*args->value("--patient"));
  if (!entries.ok()) return fail(entries.status());
  std::vector<int> functions;
  for (const io::ManifestEntry& e : *entries) {
    auto f = model->function_id(e.function);
    if (!f.ok()) return fail(f.status().with_context("patient manifest line " + std::to_string(e.line)));
    if (*f < 0) return fail(Status(ErrorCode::kInvalidArgument, "patient manifest line " + std::to_string(e.line) + ": the function label is required"));
    functions.push_back(*f);
  }
  auto features = manifest_features(*entries, model->features, *threads, args->has("--quiet"));
  if (!features.ok()) return fail(features.status());
  Eigen::MatrixXd to_library(static_cast<Eigen::Index>(entries->size()), static_cast<Eigen::Index>(model->size()));
  for (std::size_t i = 0; i < entries->size(); ++i) {
    auto row = combined_distances(*model, (*features)[i]);
    if (!row.ok()) return fail(row.status().with_context((*entries)[i].path));
    to_library.row(static_cast<Eigen::Index>(i)) = row->transpose();
  }
  auto ranked = rank_replacements(to_library, functions, model->labels, model->function_consistency, *missing, *strategy);
  if (!ranked.ok()) return fail(ranked.status());
  if (ranked->empty()) {
    return fail(Status(ErrorCode::kNotFound, "replace: no style of the model has a '" + *args->value("--missing") +
                                                 "' together with one of the patient's functions, so no candidate can be ranked"));
  }
  nlohmann::json candidates = nlohmann::json::array();
  for (std::size_t i = 0; i < std::min<std::size_t>(static_cast<std::size_t>(*top), ranked->size()); ++i) {
    const ReplacementCandidate& c = (*ranked)[i];
    const std::string& style = model->style_names[static_cast<std::size_t>(c.style)];
    const std::string& path = model->paths[static_cast<std::size_t>(c.library_index)];
    candidates.push_back({{"style", style}, {"path", path}, {"score", c.score}});
    if (!args->has("--json")) std::cout << i + 1 << ". " << style << "  " << path << "  (score " << c.score << ")\n";
  }
  if (args->has("--json")) {
    print_json({{"version", 1}, {"missing", *args->value("--missing")}, {"strategy", strategy_name(*strategy)}, {"candidates", candidates}});
  }
  return 0;
}

}  // namespace turnstyle::cli
