// `turnstyle train MANIFEST -o MODEL [--descriptors outline|3d|all|spectral] [--spectral] [--outline height|height+width] [--threads N]
// [--prior MODEL] [--quiet] [--json]`: every shape's features, all dissimilarities, TCF weights (§7.3.1);
// `train --library DB -o MODEL ...` the same from a library's stored features.
#include <algorithm>
#include <cmath>
#include <iostream>
#include <optional>

#include "cli.h"
#include "results_json.h"
#include "turnstyle/io/mesh_io.h"
#include "turnstyle/io/sqlite_library.h"
#include "turnstyle/store/library.h"

namespace turnstyle::cli {

namespace {

/// The training shapes: a manifest's files with their features computed, or a library's
/// labelled shapes computed with `options`.
Result<std::vector<TrainingShape>> training_set(const Args& args, const FeatureOptions& options, unsigned threads) {
  if (auto library = args.value("--library")) {
    TS_ASSIGN_OR_RETURN(std::unique_ptr<io::SqliteLibrary> store, io::SqliteLibrary::open(*library, io::LibraryAccess::kReadOnly));
    return training_shapes(*store, options);
  }
  TS_ASSIGN_OR_RETURN(std::vector<io::ManifestEntry> entries, io::read_manifest(args.positional[0]));
  TS_ASSIGN_OR_RETURN(std::vector<ShapeFeatures> features, manifest_features(entries, options, threads, args.has("--quiet")));
  std::vector<TrainingShape> shapes;
  for (std::size_t i = 0; i < entries.size(); ++i) shapes.push_back({entries[i].path, entries[i].style, entries[i].function, std::move(features[i])});
  return shapes;
}

}  // namespace

int cmd_train(const std::vector<std::string>& argv) {
  auto args = parse_args(argv, {"-o", "--descriptors", "--outline", "--threads", "--library", "--prior"}, {"--spectral", "--quiet", "--json"});
  if (!args.ok()) return usage_error(args.status().message());
  if (args->positional.size() != (args->value("--library") ? 0u : 1u) || !args->value("-o")) {
    return usage_error("train needs MANIFEST (or --library DB) and -o MODEL");
  }
  auto choice = metric_flags(*args);
  if (!choice.ok()) return fail(choice.status());
  auto threads = threads_flag(*args);
  if (!threads.ok()) return fail(threads.status());
  std::optional<Model> prior;
  if (auto path = args->value("--prior")) {
    auto m = load_model(*path);
    if (!m.ok()) return fail(m.status());
    prior = std::move(*m);
  }
  auto training = training_set(*args, choice->options, *threads);
  if (!training.ok()) return fail(training.status());
  std::vector<TrainingShape> shapes = std::move(*training);
  std::vector<Eigen::MatrixXd> metrics;
  auto model = train_model(std::move(shapes), choice->options, {.metrics = choice->set, .threads = *threads, .outline = choice->outline},
                           prior ? &metrics : nullptr);
  if (!model.ok()) return fail(model.status());
  // A side the training labels learn nothing for (one set plus one function known) reads the
  // prior's, learned on a lab's other sets.
  CarriedSides carried;
  if (prior) {
    auto sides = carry_model_label_metric(*model, metrics, *prior);
    if (!sides.ok()) return fail(sides.status().with_context(*args->value("--prior")));
    carried = *sides;
  }
  const std::vector<std::uint8_t> bytes = serialize(*model);
  if (Status s = io::write_file_bytes(*args->value("-o"), bytes); !s.ok()) return fail(s);

  if (args->has("--json")) {
    nlohmann::json doc = json::training(*args->value("-o"), *model, bytes.size());
    if (prior) doc["prior"] = json::prior(*args->value("--prior"), *prior, carried);
    print_json(doc);
    return 0;
  }
  std::cout << "trained " << *args->value("-o") << ": " << model->size() << " shapes, " << model->style_names.size() << " styles, "
            << model->function_names.size() << " functions, " << model->metric_names.size() << " metrics ("
            << metric_set_name(model->metric_set) << "), " << bytes.size() << " bytes\n"
            << json::label_metric_line(model->label_metric) << '\n';
  if (prior) std::cout << json::prior_line(*args->value("--prior"), *prior, carried) << '\n';
  if (!model->weights.consistency_defined) {
    std::cout << "consistency weights: not defined (needs two functions sharing two style pairs); metrics weighted equally\n";
    return 0;
  }
  std::vector<std::size_t> order;
  for (std::size_t k = 0; k < model->metric_names.size(); ++k) {
    if (!std::isnan(model->weights.tcf(static_cast<Eigen::Index>(k)))) order.push_back(k);
  }
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return model->weights.tcf(static_cast<Eigen::Index>(a)) < model->weights.tcf(static_cast<Eigen::Index>(b));
  });
  std::cout << "most consistent metrics (TCF):";
  for (std::size_t i = 0; i < std::min<std::size_t>(5, order.size()); ++i) {
    std::cout << ' ' << model->metric_names[order[i]] << " (" << model->weights.tcf(static_cast<Eigen::Index>(order[i])) << ")";
  }
  std::cout << "\nTCF of D_f: " << total_consistency(model->function_consistency) << '\n';
  return 0;
}

}  // namespace turnstyle::cli
