// `turnstyle experiment chess --data DIR [--descriptors outline|3d|all|spectral] [--outline height|height+width] [--weights all|training]
// [--threads N] [--quiet] [--json]`: the chess sorting protocol of §7.5.1 / §7.5.6.
#include "experiments.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "cli.h"
#include "report.h"
#include "results_json.h"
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

Status count_mismatches(const RunMatrices& distances, const std::vector<ShapeLabel>& known, const std::vector<ShapeLabel>& truth,
                        int styles, int functions, bool multistep, RunMismatch& run) {
  const Eigen::MatrixXd& style = distances.style.size() > 0 ? distances.style : distances.function;
  TS_ASSIGN_OR_RETURN(SortResult sorted, sort_shapes(distances.function, style, known, styles, functions, {.multistep = multistep}));
  run.confusion.assign(static_cast<std::size_t>(functions) * static_cast<std::size_t>(functions), 0);
  for (std::size_t i = 0; i < truth.size(); ++i) {
    if (!known[i].complete() && sorted.labels[i].function >= 0) {
      ++run.confusion[static_cast<std::size_t>(truth[i].function) * static_cast<std::size_t>(functions) + static_cast<std::size_t>(sorted.labels[i].function)];
    }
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
    TS_ASSIGN_OR_RETURN(const RunMatrices d, distances(known));
    return count_mismatches(d, known, truth, styles, functions, multistep, runs[r]);
  }));
  return runs;
}

Result<std::vector<RunMismatch>> chess_protocol(const Eigen::MatrixXd& distances, const std::vector<ShapeLabel>& truth, int styles,
                                                int functions, bool multistep, unsigned threads) {
  return chess_protocol(RunMatrices{distances, {}}, truth, styles, functions, multistep, threads);
}

Result<std::vector<RunMismatch>> chess_protocol(const RunMatrices& distances, const std::vector<ShapeLabel>& truth, int styles,
                                                int functions, bool multistep, unsigned threads) {
  return chess_protocol([&](const std::vector<ShapeLabel>&) -> Result<RunMatrices> { return distances; }, truth, styles, functions,
                        multistep, threads);
}

Result<std::vector<RunMismatch>> chess_protocol_training_weights(const std::vector<Eigen::MatrixXd>& metrics, std::span<const int> families,
                                                                 const std::vector<ShapeLabel>& truth, int styles, int functions,
                                                                 bool multistep, unsigned threads, const Model* prior) {
  const RunDistances learned = [&](const std::vector<ShapeLabel>& known) -> Result<RunMatrices> {
    TS_ASSIGN_OR_RETURN(ConsistencyWeights w, consistency_weights(metrics, known, functions, families));
    TS_ASSIGN_OR_RETURN(Eigen::MatrixXd d, combine_metrics(metrics, w));
    // The function and style metrics `train` on the run's known shapes would learn.
    std::vector<Eigen::Index> keep;
    std::vector<ShapeLabel> labels;
    for (std::size_t i = 0; i < known.size(); ++i) {
      if (known[i].complete()) keep.push_back(static_cast<Eigen::Index>(i)), labels.push_back(known[i]);
    }
    std::vector<Eigen::MatrixXd> sub;
    for (const Eigen::MatrixXd& m : metrics) sub.push_back(m(keep, keep));
    TS_ASSIGN_OR_RETURN(LabelMetric label, learn_label_metric(sub, labels, w));
    if (prior != nullptr && !(label.function.learned && label.style.learned)) {
      TS_ASSIGN_OR_RETURN(const LabelMetric carried, carry_label_metric(prior->label_metric, prior->weights.sigma, metrics, w));
      if (!label.function.learned) label.function = carried.function;
      if (!label.style.learned) label.style = carried.style;
    }
    if (!label.learned()) return RunMatrices{std::move(d), {}};
    RunMatrices out;
    TS_ASSIGN_OR_RETURN(out.function, side_distances(metrics, label.function));
    TS_ASSIGN_OR_RETURN(out.style, side_distances(metrics, label.style));
    return out;
  };
  return chess_protocol(learned, truth, styles, functions, multistep, threads);
}

namespace {

/// The rows and columns `keep` of every metric.
std::vector<Eigen::MatrixXd> restrict_metrics(const std::vector<Eigen::MatrixXd>& metrics, const std::vector<Eigen::Index>& keep) {
  std::vector<Eigen::MatrixXd> out;
  out.reserve(metrics.size());
  for (const Eigen::MatrixXd& m : metrics) out.push_back(m(keep, keep));
  return out;
}

/// The shapes of the styles `styles` (model style ids), with their labels renumbered so that
/// those styles are 0, 1, … in order; functions keep their ids.
std::vector<Eigen::Index> shapes_of(const Model& model, const std::vector<int>& styles, std::vector<ShapeLabel>& labels) {
  std::vector<Eigen::Index> keep;
  labels.clear();
  for (std::size_t i = 0; i < model.size(); ++i) {
    const auto it = std::find(styles.begin(), styles.end(), model.labels[i].style);
    if (it == styles.end()) continue;
    keep.push_back(static_cast<Eigen::Index>(i));
    labels.push_back({static_cast<int>(it - styles.begin()), model.labels[i].function});
  }
  return keep;
}

}  // namespace

Result<std::vector<SetFold>> chess_leave_sets_out(const Model& model, const std::vector<Eigen::MatrixXd>& metrics, int folds,
                                                  unsigned threads) {
  const int styles = static_cast<int>(model.style_names.size()), functions = static_cast<int>(model.function_names.size());
  if (folds < 2 || styles < 2 * folds) {
    return Status(ErrorCode::kInvalidArgument, "leave-sets-out needs 2 or more folds of at least 2 sets each (" + std::to_string(styles) +
                                                   " sets, " + std::to_string(folds) + " folds)");
  }
  const std::vector<int> families = metric_families(model.metric_names);
  std::vector<SetFold> out(static_cast<std::size_t>(folds));
  for (int f = 0; f < folds; ++f) {
    SetFold& fold = out[static_cast<std::size_t>(f)];
    std::vector<int> test, train;
    for (int s = 0; s < styles; ++s) {
      (s % folds == f ? test : train).push_back(s);
      (s % folds == f ? fold.test_sets : fold.learned_on).push_back(model.style_names[static_cast<std::size_t>(s)]);
    }
    std::vector<ShapeLabel> train_labels, test_labels;
    const std::vector<Eigen::Index> train_shapes = shapes_of(model, train, train_labels), test_shapes = shapes_of(model, test, test_labels);
    TS_ASSIGN_OR_RETURN(fold.weights, consistency_weights(restrict_metrics(metrics, train_shapes), train_labels, functions, families));
    const std::vector<Eigen::MatrixXd> test_metrics = restrict_metrics(metrics, test_shapes);
    TS_ASSIGN_OR_RETURN(const Eigen::MatrixXd d, combine_metrics(test_metrics, fold.weights));
    const int test_styles = static_cast<int>(test.size());
    fold.unknowns = (test_styles - 1) * (functions - 1);
    TS_ASSIGN_OR_RETURN(fold.single, chess_protocol(d, test_labels, test_styles, functions, false, threads));
    TS_ASSIGN_OR_RETURN(fold.multistep, chess_protocol(d, test_labels, test_styles, functions, true, threads));
    TS_ASSIGN_OR_RETURN(fold.baseline_single,
                        chess_protocol_training_weights(test_metrics, families, test_labels, test_styles, functions, false, threads));
    TS_ASSIGN_OR_RETURN(fold.baseline_multistep,
                        chess_protocol_training_weights(test_metrics, families, test_labels, test_styles, functions, true, threads));
    TS_ASSIGN_OR_RETURN(fold.label_metric, learn_label_metric(restrict_metrics(metrics, train_shapes), train_labels, fold.weights));
    RunMatrices sides;
    TS_ASSIGN_OR_RETURN(sides.function, side_distances(test_metrics, fold.label_metric.function));
    TS_ASSIGN_OR_RETURN(sides.style, side_distances(test_metrics, fold.label_metric.style));
    TS_ASSIGN_OR_RETURN(fold.label_single, chess_protocol(sides, test_labels, test_styles, functions, false, threads));
    TS_ASSIGN_OR_RETURN(fold.label_multistep, chess_protocol(sides, test_labels, test_styles, functions, true, threads));
  }
  return out;
}

Eigen::Vector3d mismatch_fractions(const std::vector<SetFold>& folds, std::vector<RunMismatch> SetFold::*runs) {
  Eigen::Vector3d wrong = Eigen::Vector3d::Zero();
  double unknowns = 0;
  for (const SetFold& fold : folds) {
    for (const RunMismatch& r : fold.*runs) {
      wrong += Eigen::Vector3d(r.total, r.function_wrong, r.style_wrong);
      unknowns += fold.unknowns;
    }
  }
  return unknowns > 0 ? Eigen::Vector3d(wrong / unknowns) : wrong;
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
                                                     bool quiet, std::vector<FeatureVerdict>* verdicts) {
  TS_ASSIGN_OR_RETURN(std::vector<io::ManifestEntry> entries, io::read_manifest(manifest));
  TS_ASSIGN_OR_RETURN(std::vector<ShapeFeatures> features, manifest_features(entries, options, threads, quiet, verdicts));
  std::vector<TrainingShape> shapes;
  for (std::size_t i = 0; i < entries.size(); ++i) shapes.push_back({entries[i].path, entries[i].style, entries[i].function, std::move(features[i])});
  return shapes;
}

Result<ChessExperiment> chess_experiment(std::vector<TrainingShape> shapes, const FeatureOptions& features, MetricSet metrics,
                                         unsigned threads, ChessWeights weights, OutlineMetrics outline, const Model* prior) {
  ChessExperiment e;
  e.weights = weights;
  TS_ASSIGN_OR_RETURN(e.model, train_model(std::move(shapes), features, {.metrics = metrics, .threads = threads, .outline = outline}, &e.metrics));
  if (prior != nullptr) {
    if (weights == ChessWeights::kAllLabels) return Status(ErrorCode::kInvalidArgument, "a prior metric is for the training setting, not --weights all");
    TS_RETURN_IF_ERROR(check_prior(e.model, *prior));
    for (const std::string& set : prior->style_names) {
      if (std::find(e.model.style_names.begin(), e.model.style_names.end(), set) != e.model.style_names.end()) {
        return Status(ErrorCode::kInvalidArgument, "the prior model was trained on set '" + set + "', which the data holds: its figures would be measured on what it learned from");
      }
    }
  }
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
  const std::vector<int> families = metric_families(e.model.metric_names);
  TS_ASSIGN_OR_RETURN(e.single, chess_protocol_training_weights(e.metrics, families, e.model.labels, styles, functions, false, threads, prior));
  TS_ASSIGN_OR_RETURN(e.multistep, chess_protocol_training_weights(e.metrics, families, e.model.labels, styles, functions, true, threads, prior));
  return e;
}

Result<ChessExperiment> run_chess_experiment(const std::string& manifest, MetricSet metrics, unsigned threads, bool quiet,
                                             ChessWeights weights, OutlineMetrics outline, const Model* prior) {
  const FeatureOptions options = metric_feature_options(metrics, false);
  std::vector<FeatureVerdict> verdicts;
  TS_ASSIGN_OR_RETURN(std::vector<TrainingShape> shapes, labelled_features(manifest, options, threads, quiet, &verdicts));
  TS_ASSIGN_OR_RETURN(ChessExperiment e, chess_experiment(std::move(shapes), options, metrics, threads, weights, outline, prior));
  e.verdicts = std::move(verdicts);
  return e;
}

Result<Eigen::MatrixXd> label_free_distances(const Model& model, const std::vector<Eigen::MatrixXd>& metrics) {
  const std::vector<ShapeLabel> unlabelled(model.size());
  TS_ASSIGN_OR_RETURN(const ConsistencyWeights w,
                      consistency_weights(metrics, unlabelled, static_cast<int>(model.function_names.size()), metric_families(model.metric_names)));
  return combine_metrics(metrics, w);
}

namespace {

/// `experiment chess --folds K`: chess_leave_sets_out on the manifest's sets, as text or JSON.
int chess_folds(const std::string& manifest, MetricSet set, OutlineMetrics outline, int folds, unsigned threads, bool quiet, bool json) {
  const FeatureOptions options = metric_feature_options(set, false);
  auto shapes = labelled_features(manifest, options, threads, quiet);
  if (!shapes.ok()) return fail(shapes.status());
  std::vector<Eigen::MatrixXd> metrics;
  auto model = train_model(std::move(*shapes), options, {.metrics = set, .threads = threads, .outline = outline}, &metrics);
  if (!model.ok()) return fail(model.status());
  if (model->style_names.size() * model->function_names.size() != model->size()) {
    return fail(Status(ErrorCode::kInvalidArgument, "the chess protocol needs every style × function exactly once"));
  }
  auto result = chess_leave_sets_out(*model, metrics, folds, threads);
  if (!result.ok()) return fail(result.status());
  const auto fractions = [&](std::vector<RunMismatch> SetFold::*runs) {
    const Eigen::Vector3d f = mismatch_fractions(*result, runs);
    return nlohmann::json{{"total", f(0)}, {"function_mismatches", f(1)}, {"style_mismatches", f(2)}};
  };
  if (json) {
    nlohmann::json list = nlohmann::json::array();
    for (const SetFold& fold : *result) {
      list.push_back({{"test_sets", fold.test_sets}, {"learned_on", fold.learned_on}, {"unknowns_per_run", fold.unknowns},
                      {"consistency_defined", fold.weights.consistency_defined},
                      {"single", mismatch_json(fold.single, fold.test_sets, model->function_names)},
                      {"multistep", mismatch_json(fold.multistep, fold.test_sets, model->function_names)},
                      {"baseline_single", mismatch_json(fold.baseline_single, fold.test_sets, model->function_names)},
                      {"baseline_multistep", mismatch_json(fold.baseline_multistep, fold.test_sets, model->function_names)},
                      {"label_metric", json::label_metric(fold.label_metric)},
                      {"label_single", mismatch_json(fold.label_single, fold.test_sets, model->function_names)},
                      {"label_multistep", mismatch_json(fold.label_multistep, fold.test_sets, model->function_names)}});
    }
    print_json({{"version", 1}, {"experiment", "chess"}, {"descriptors", metric_set_name(set)}, {"outline", outline_metrics_name(outline)},
                {"weights", "learned on the other folds"}, {"folds", list},
                {"fractions", {{"single", fractions(&SetFold::single)}, {"multistep", fractions(&SetFold::multistep)},
                               {"baseline_single", fractions(&SetFold::baseline_single)},
                               {"baseline_multistep", fractions(&SetFold::baseline_multistep)},
                               {"label_single", fractions(&SetFold::label_single)},
                               {"label_multistep", fractions(&SetFold::label_multistep)}}}});
    return 0;
  }
  std::cout << "chess sorting, descriptors: " << metric_set_name(set) << ", leave sets out: " << folds << " folds of "
            << model->style_names.size() << " sets; D_f's weights learned (eq. 7.5) with every label of the other folds' sets, the "
            << "protocol run on each fold's sets\n";
  auto percent = [](const Eigen::Vector3d& f) {
    char cell[64];
    std::snprintf(cell, sizeof cell, "%4.1f %% / %4.1f %% / %4.1f %%", 100 * f(0), 100 * f(1), 100 * f(2));
    return std::string(cell);
  };
  for (std::size_t f = 0; f < result->size(); ++f) {
    const SetFold& fold = (*result)[f];
    std::string sets;
    for (const std::string& s : fold.test_sets) sets += (sets.empty() ? "" : ", ") + s;
    std::cout << "\nfold " << f + 1 << ": " << sets << " (" << fold.unknowns << " unknowns per run; weights "
              << (fold.weights.consistency_defined ? "from the TCF" : "equal per family: no TCF defined") << ")\n"
              << "single-step assignment\n" << mismatch_table(fold.single, fold.test_sets, model->function_names)
              << "multi-step assignment\n" << mismatch_table(fold.multistep, fold.test_sets, model->function_names);
  }
  std::cout << "\nunknowns mismatched over every run (total / function / style)\n"
            << "  weights learned on the other folds, single-step   " << percent(mismatch_fractions(*result, &SetFold::single)) << '\n'
            << "  weights learned on the other folds, multi-step    " << percent(mismatch_fractions(*result, &SetFold::multistep)) << '\n'
            << "  each run's training labels only, single-step      " << percent(mismatch_fractions(*result, &SetFold::baseline_single)) << '\n'
            << "  each run's training labels only, multi-step       " << percent(mismatch_fractions(*result, &SetFold::baseline_multistep)) << '\n'
            << "  function and style metrics learned on the other folds (label_metric.h), single-step  "
            << percent(mismatch_fractions(*result, &SetFold::label_single)) << '\n'
            << "  function and style metrics learned on the other folds (label_metric.h), multi-step   "
            << percent(mismatch_fractions(*result, &SetFold::label_multistep)) << '\n';
  return 0;
}

}  // namespace

int cmd_experiment(const std::vector<std::string>& argv) {
  auto args = parse_args(argv, {"--data", "--descriptors", "--outline", "--threads", "--weights", "--folds", "--report", "--prior"},
                         {"--quiet", "--json"});
  if (!args.ok()) return usage_error(args.status().message());
  if (args->positional.size() != 1 || !args->value("--data")) return usage_error("experiment needs chess|teeth and --data DIR");
  auto threads = threads_flag(*args);
  if (!threads.ok()) return fail(threads.status());
  const std::string manifest = (std::filesystem::path(*args->value("--data")) / "manifest.csv").string();
  if (args->positional[0] == "teeth") {
    // The teeth protocol has one setting (3D descriptors, weights from every label, §7.5.2).
    for (const char* flag : {"--descriptors", "--outline", "--weights", "--folds", "--prior"}) {
      if (args->value(flag)) return usage_error(std::string("experiment teeth takes no ") + flag + " (its metrics are the 3D descriptors)");
    }
    std::optional<TeethReportPlace> report;
    if (auto dir = args->value("--report")) {
      report = TeethReportPlace{*dir, *args->value("--data"), "turnstyle experiment"};
      for (const std::string& a : argv) report->command += " " + a;
    }
    return cmd_experiment_teeth(manifest, *threads, args->has("--quiet"), args->has("--json"), report);
  }
  if (args->positional[0] != "chess") return usage_error("unknown experiment '" + args->positional[0] + "' (chess, teeth)");
  auto set = parse_metric_set(args->value("--descriptors").value_or("outline"));
  if (!set.ok()) return fail(set.status());
  // Weights from each run's training labels by default: the unknowns' labels never reach D_f.
  // `--weights all` is the thesis's §7.5.6 setting (every label known when learning).
  const std::string weights_name = args->value("--weights").value_or("training");
  if (weights_name != "all" && weights_name != "training") return usage_error("--weights is all or training, not '" + weights_name + "'");
  const ChessWeights weights = weights_name == "all" ? ChessWeights::kAllLabels : ChessWeights::kTrainingLabels;
  auto outline = parse_outline_metrics(args->value("--outline").value_or("height+width"));
  if (!outline.ok()) return fail(outline.status());
  if (args->value("--folds")) {
    if (args->value("--weights")) return usage_error("--folds learns the weights on the other folds' sets, so it takes no --weights");
    if (args->value("--report")) return usage_error("--report draws the protocol's runs on the whole data, so it takes no --folds");
    if (args->value("--prior")) return usage_error("--folds learns its metrics on the other folds' sets, so it takes no --prior");
    const auto folds = count_flag(*args, "--folds", 2, 64, 3);
    if (!folds.ok()) return usage_error(folds.status().message());
    return chess_folds(manifest, *set, *outline, static_cast<int>(*folds), *threads, args->has("--quiet"), args->has("--json"));
  }
  std::optional<Model> prior;
  if (auto path = args->value("--prior")) {
    if (weights == ChessWeights::kAllLabels) return usage_error("--prior carries a metric learned elsewhere into each run; --weights all learns from every label");
    auto m = load_model(*path);
    if (!m.ok()) return fail(m.status());
    prior = std::move(*m);
  }
  auto e = run_chess_experiment(manifest, *set, *threads, args->has("--quiet"), weights, *outline, prior ? &*prior : nullptr);
  if (!e.ok()) return fail(e.status());
  // The runs learn no side of their own (one set plus one function known): each reads the prior's learned sides.
  const CarriedSides carried = prior ? CarriedSides{prior->label_metric.function.learned, prior->label_metric.style.learned} : CarriedSides{};
  if (auto dir = args->value("--report")) {
    ChessReport report{.experiment = &*e, .distances = e->model.combined, .data = *args->value("--data"), .command = "turnstyle experiment"};
    for (const std::string& a : argv) report.command += " " + a;
    if (weights == ChessWeights::kTrainingLabels) {
      auto d = label_free_distances(e->model, e->metrics);
      if (!d.ok()) return fail(d.status());
      report.distances = std::move(*d);
    }
    if (Status st = write_chess_report(*dir, report); !st.ok()) return fail(st);
  }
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
    nlohmann::json doc = {{"version", 1},
                          {"experiment", "chess"},
                          {"descriptors", metric_set_name(*set)},
                          {"outline", outline_metrics_name(*outline)},
                          {"weights", weights_name},
                          {"shapes", shapes},
                          {"single", mismatch_json(e->single, styles, functions)},
                          {"multistep", mismatch_json(e->multistep, styles, functions)}};
    // The D_f of every label is the §7.5.6 setting's alone: no run of the training setting sorts with it.
    if (weights == ChessWeights::kAllLabels) doc["distances"] = distances;
    if (prior) doc["prior"] = json::prior(*args->value("--prior"), *prior, carried);
    print_json(doc);
    return 0;
  }
  std::cout << "chess sorting, descriptors: " << metric_set_name(*set) << ", consistency weights from "
            << (weights == ChessWeights::kAllLabels ? "every label (§7.5.6)" : "each run's training labels") << ", " << e->model.size() << " pieces, "
            << e->single.size() << " runs (one training style and one training function each)\n";
  if (prior) std::cout << json::prior_line(*args->value("--prior"), *prior, carried) << '\n';
  std::cout << "\n"
            << "single-step assignment (Table 7.3 form)\n" << mismatch_table(e->single, styles, functions) << '\n'
            << "multi-step assignment (Table 7.4 form)\n" << mismatch_table(e->multistep, styles, functions);
  return 0;
}

}  // namespace turnstyle::cli
