// `turnstyle experiment chess --data DIR [--descriptors outline|3d|all|spectral] [--outline height|height+width] [--weights all|training]
// [--threads N] [--quiet] [--json]`: the chess sorting protocol of §7.5.1 / §7.5.6.
#include "experiments.h"

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "cli.h"
#include "turnstyle/base/parallel.h"

namespace turnstyle::cli {

namespace {

/// The training labels of run `r`: style r / functions complete, function r % functions complete.
std::vector<ShapeLabel> run_training(const std::vector<ShapeLabel>& truth, RunMismatch& run, std::size_t r, int functions) {
  run.style = static_cast<int>(r) / functions;
  run.function = static_cast<int>(r) % functions;
  std::vector<ShapeLabel> known = truth;
  for (ShapeLabel& l : known) {
    if (l.style != run.style && l.function != run.function) l = {};
  }
  return known;
}

Status count_mismatches(const Eigen::MatrixXd& distances, const std::vector<ShapeLabel>& known, const std::vector<ShapeLabel>& truth,
                        int styles, int functions, bool multistep, RunMismatch& run) {
  TS_ASSIGN_OR_RETURN(SortResult sorted, sort_shapes(distances, known, styles, functions, {.multistep = multistep}));
  for (std::size_t i = 0; i < truth.size(); ++i) {
    const bool f = sorted.labels[i].function != truth[i].function, s = sorted.labels[i].style != truth[i].style;
    run.function_wrong += f;
    run.style_wrong += s;
    run.total += f || s;
  }
  return Status();
}

}  // namespace

Result<std::vector<RunMismatch>> chess_protocol(const RunDistances& distances, const std::vector<ShapeLabel>& truth, int styles,
                                                int functions, bool multistep, unsigned threads) {
  std::vector<RunMismatch> runs(static_cast<std::size_t>(styles) * static_cast<std::size_t>(functions));
  TS_RETURN_IF_ERROR(parallel_for(runs.size(), threads, [&](std::size_t r) -> Status {
    const std::vector<ShapeLabel> known = run_training(truth, runs[r], r, functions);
    TS_ASSIGN_OR_RETURN(Eigen::MatrixXd d, distances(known));
    return count_mismatches(d, known, truth, styles, functions, multistep, runs[r]);
  }));
  return runs;
}

Result<std::vector<RunMismatch>> chess_protocol(const Eigen::MatrixXd& distances, const std::vector<ShapeLabel>& truth, int styles,
                                                int functions, bool multistep, unsigned threads) {
  return chess_protocol([&](const std::vector<ShapeLabel>&) -> Result<Eigen::MatrixXd> { return distances; }, truth, styles, functions,
                        multistep, threads);
}

Result<std::vector<RunMismatch>> chess_protocol_training_weights(const std::vector<Eigen::MatrixXd>& metrics, std::span<const int> families,
                                                                 const std::vector<ShapeLabel>& truth, int styles, int functions,
                                                                 bool multistep, unsigned threads) {
  const RunDistances learned = [&](const std::vector<ShapeLabel>& known) -> Result<Eigen::MatrixXd> {
    TS_ASSIGN_OR_RETURN(ConsistencyWeights w, consistency_weights(metrics, known, functions, families));
    return combine_metrics(metrics, w);
  };
  return chess_protocol(learned, truth, styles, functions, multistep, threads);
}

Eigen::Vector3d mean_mismatches(const std::vector<RunMismatch>& runs) {
  Eigen::Vector3d m = Eigen::Vector3d::Zero();
  for (const RunMismatch& r : runs) m += Eigen::Vector3d(r.total, r.function_wrong, r.style_wrong);
  return runs.empty() ? m : Eigen::Vector3d(m / static_cast<double>(runs.size()));
}

std::string mismatch_table(const std::vector<RunMismatch>& runs, const std::vector<std::string>& styles,
                           const std::vector<std::string>& functions) {
  std::ostringstream out;
  char cell[64];
  std::snprintf(cell, sizeof cell, "%-10s", "style\\fn");
  out << cell;
  for (const std::string& f : functions) {
    std::snprintf(cell, sizeof cell, "%15s", f.c_str());
    out << cell;
  }
  out << "      mean\n";
  for (std::size_t s = 0; s < styles.size(); ++s) {
    std::snprintf(cell, sizeof cell, "%-10s", styles[s].c_str());
    out << cell;
    std::vector<RunMismatch> row;
    for (const RunMismatch& r : runs) {
      if (r.style != static_cast<int>(s)) continue;
      std::snprintf(cell, sizeof cell, "%15s", (std::to_string(r.total) + "/" + std::to_string(r.function_wrong) + "/" + std::to_string(r.style_wrong)).c_str());
      out << cell;
      row.push_back(r);
    }
    const Eigen::Vector3d m = mean_mismatches(row);
    std::snprintf(cell, sizeof cell, "  %.1f/%.1f/%.1f\n", m(0), m(1), m(2));
    out << cell;
  }
  std::snprintf(cell, sizeof cell, "%-10s", "mean");
  out << cell;
  for (std::size_t f = 0; f < functions.size(); ++f) {
    std::vector<RunMismatch> col;
    for (const RunMismatch& r : runs) {
      if (r.function == static_cast<int>(f)) col.push_back(r);
    }
    const Eigen::Vector3d m = mean_mismatches(col);
    char value[48];
    std::snprintf(value, sizeof value, "%.1f/%.1f/%.1f", m(0), m(1), m(2));
    std::snprintf(cell, sizeof cell, "%15s", value);
    out << cell;
  }
  const Eigen::Vector3d m = mean_mismatches(runs);
  std::snprintf(cell, sizeof cell, "  %.1f/%.1f/%.1f\n", m(0), m(1), m(2));
  out << cell << "(cells: mismatched total / function / style of the remaining pieces)\n";
  return out.str();
}

nlohmann::json mismatch_json(const std::vector<RunMismatch>& runs, const std::vector<std::string>& styles,
                             const std::vector<std::string>& functions) {
  nlohmann::json list = nlohmann::json::array();
  for (const RunMismatch& r : runs) {
    list.push_back({{"style", styles[static_cast<std::size_t>(r.style)]},
                    {"function", functions[static_cast<std::size_t>(r.function)]},
                    {"total", r.total},
                    {"function_mismatches", r.function_wrong},
                    {"style_mismatches", r.style_wrong}});
  }
  const Eigen::Vector3d m = mean_mismatches(runs);
  return {{"runs", list}, {"mean", {{"total", m(0)}, {"function_mismatches", m(1)}, {"style_mismatches", m(2)}}}};
}

Result<std::vector<TrainingShape>> labelled_features(const std::string& manifest, const FeatureOptions& options, unsigned threads,
                                                     bool quiet) {
  TS_ASSIGN_OR_RETURN(std::vector<io::ManifestEntry> entries, io::read_manifest(manifest));
  TS_ASSIGN_OR_RETURN(std::vector<ShapeFeatures> features, manifest_features(entries, options, threads, quiet));
  std::vector<TrainingShape> shapes;
  for (std::size_t i = 0; i < entries.size(); ++i) shapes.push_back({entries[i].path, entries[i].style, entries[i].function, std::move(features[i])});
  return shapes;
}

Result<ChessExperiment> chess_experiment(std::vector<TrainingShape> shapes, const FeatureOptions& features, MetricSet metrics,
                                         unsigned threads, ChessWeights weights, OutlineMetrics outline) {
  ChessExperiment e;
  TS_ASSIGN_OR_RETURN(e.model, train_model(std::move(shapes), features, {.metrics = metrics, .threads = threads, .outline = outline}));
  const int styles = static_cast<int>(e.model.style_names.size()), functions = static_cast<int>(e.model.function_names.size());
  if (static_cast<std::size_t>(styles) * static_cast<std::size_t>(functions) != e.model.size()) {
    return Status(ErrorCode::kInvalidArgument, "the chess protocol needs every style × function exactly once (" + std::to_string(styles) + " × " +
                                                   std::to_string(functions) + " labels, " + std::to_string(e.model.size()) + " shapes)");
  }
  if (weights == ChessWeights::kAllLabels) {
    TS_ASSIGN_OR_RETURN(e.single, chess_protocol(e.model.combined, e.model.labels, styles, functions, false, threads));
    TS_ASSIGN_OR_RETURN(e.multistep, chess_protocol(e.model.combined, e.model.labels, styles, functions, true, threads));
    return e;
  }
  TS_ASSIGN_OR_RETURN(std::vector<Eigen::MatrixXd> per_metric, training_metrics(e.model, threads));
  const std::vector<int> families = metric_families(e.model.metric_names);
  TS_ASSIGN_OR_RETURN(e.single, chess_protocol_training_weights(per_metric, families, e.model.labels, styles, functions, false, threads));
  TS_ASSIGN_OR_RETURN(e.multistep, chess_protocol_training_weights(per_metric, families, e.model.labels, styles, functions, true, threads));
  return e;
}

Result<ChessExperiment> run_chess_experiment(const std::string& manifest, MetricSet metrics, unsigned threads, bool quiet,
                                             ChessWeights weights, OutlineMetrics outline) {
  const FeatureOptions options = metric_feature_options(metrics, false);
  TS_ASSIGN_OR_RETURN(std::vector<TrainingShape> shapes, labelled_features(manifest, options, threads, quiet));
  return chess_experiment(std::move(shapes), options, metrics, threads, weights, outline);
}

int cmd_experiment(const std::vector<std::string>& argv) {
  auto args = parse_args(argv, {"--data", "--descriptors", "--outline", "--threads", "--weights"}, {"--quiet", "--json"});
  if (!args.ok()) return usage_error(args.status().message());
  if (args->positional.size() != 1 || !args->value("--data")) return usage_error("experiment needs chess|teeth and --data DIR");
  auto threads = threads_flag(*args);
  if (!threads.ok()) return fail(threads.status());
  const std::string manifest = (std::filesystem::path(*args->value("--data")) / "manifest.csv").string();
  if (args->positional[0] == "teeth") {
    // The teeth protocol has one setting (3D descriptors, weights from every label, §7.5.2).
    for (const char* flag : {"--descriptors", "--outline", "--weights"}) {
      if (args->value(flag)) return usage_error(std::string("experiment teeth takes no ") + flag + " (its metrics are the 3D descriptors)");
    }
    return cmd_experiment_teeth(manifest, *threads, args->has("--quiet"), args->has("--json"));
  }
  if (args->positional[0] != "chess") return usage_error("unknown experiment '" + args->positional[0] + "' (chess, teeth)");
  auto set = parse_metric_set(args->value("--descriptors").value_or("outline"));
  if (!set.ok()) return fail(set.status());
  const std::string weights_name = args->value("--weights").value_or("all");
  if (weights_name != "all" && weights_name != "training") return usage_error("--weights is all or training, not '" + weights_name + "'");
  const ChessWeights weights = weights_name == "all" ? ChessWeights::kAllLabels : ChessWeights::kTrainingLabels;
  auto outline = parse_outline_metrics(args->value("--outline").value_or("height+width"));
  if (!outline.ok()) return fail(outline.status());
  auto e = run_chess_experiment(manifest, *set, *threads, args->has("--quiet"), weights, *outline);
  if (!e.ok()) return fail(e.status());
  const auto& styles = e->model.style_names;
  const auto& functions = e->model.function_names;
  if (args->has("--json")) {
    nlohmann::json shapes = nlohmann::json::array(), distances = nlohmann::json::array();
    for (std::size_t i = 0; i < e->model.size(); ++i) {
      const ShapeLabel& l = e->model.labels[i];
      shapes.push_back({{"path", e->model.paths[i]},
                        {"style", styles[static_cast<std::size_t>(l.style)]},
                        {"function", functions[static_cast<std::size_t>(l.function)]}});
      const auto row = e->model.combined.row(static_cast<Eigen::Index>(i));
      distances.push_back(std::vector<double>(row.begin(), row.end()));
    }
    print_json({{"version", 1},
                {"experiment", "chess"},
                {"descriptors", metric_set_name(*set)},
                {"outline", outline_metrics_name(*outline)},
                {"weights", weights_name},
                {"shapes", shapes},
                {"distances", distances},
                {"single", mismatch_json(e->single, styles, functions)},
                {"multistep", mismatch_json(e->multistep, styles, functions)}});
    return 0;
  }
  std::cout << "chess sorting, descriptors: " << metric_set_name(*set) << ", consistency weights from "
            << (weights == ChessWeights::kAllLabels ? "every label (§7.5.6)" : "each run's training labels") << ", " << e->model.size() << " pieces, "
            << e->single.size() << " runs (one training style and one training function each)\n\n"
            << "single-step assignment (Table 7.3 form)\n" << mismatch_table(e->single, styles, functions) << '\n'
            << "multi-step assignment (Table 7.4 form)\n" << mismatch_table(e->multistep, styles, functions);
  return 0;
}

}  // namespace turnstyle::cli
