// `turnstyle experiment teeth --data DIR [--threads N] [--quiet] [--json]`: consistency
// learning on the teeth (§7.5.2, Table 7.10) and missing-tooth replacement (§7.5.3).
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <optional>
#include <set>

#include "cli.h"
#include "experiments.h"
#include "report.h"

namespace turnstyle::cli {
namespace {

std::vector<Eigen::MatrixXd> submatrices(const std::vector<Eigen::MatrixXd>& metrics, const std::vector<int>& rows, const std::vector<int>& cols) {
  std::vector<Eigen::MatrixXd> out;
  for (const Eigen::MatrixXd& m : metrics) {
    Eigen::MatrixXd s(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(cols.size()));
    for (std::size_t r = 0; r < rows.size(); ++r) {
      for (std::size_t c = 0; c < cols.size(); ++c) s(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) = m(rows[r], cols[c]);
    }
    out.push_back(std::move(s));
  }
  return out;
}

/// Shapes whose style name is in `styles`.
std::vector<int> shapes_of(const Model& m, const std::set<std::string>& styles) {
  std::vector<int> out;
  for (std::size_t i = 0; i < m.size(); ++i) {
    if (styles.count(m.style_names[static_cast<std::size_t>(m.labels[i].style)])) out.push_back(static_cast<int>(i));
  }
  return out;
}

/// The styles a replacement for `style` should come from: its mirror side, and for the
/// duplicated mouth (D and F) the duplicate's sides too (`synth teeth`'s names: one letter per
/// side, the case its side); for other names, the name with "left" and "right" exchanged.
std::set<std::string> counterparts(const std::string& style) {
  if (style.size() != 1) {
    for (const auto& [from, to] : {std::pair<std::string, std::string>{"left", "right"}, {"right", "left"}}) {
      const auto at = style.find(from);
      if (at != std::string::npos) return {style.substr(0, at) + to + style.substr(at + from.size())};
    }
    return {};
  }
  const char c = style[0];
  const char mirror = std::isupper(static_cast<unsigned char>(c)) ? static_cast<char>(std::tolower(c)) : static_cast<char>(std::toupper(c));
  std::set<std::string> out = {std::string(1, mirror)};
  const std::set<char> family = {'D', 'd', 'F', 'f'};
  if (family.count(c)) {
    for (char f : family) {
      if (f != c) out.insert(std::string(1, f));
    }
  }
  return out;
}

}  // namespace

FeatureOptions teeth_features() {
  FeatureOptions options;
  options.outline = false;
  return options;
}

Result<TeethExperiment> teeth_experiment(std::vector<TrainingShape> shapes, const FeatureOptions& features, unsigned threads) {
  TeethExperiment e;
  std::vector<Eigen::MatrixXd> metrics;
  TS_ASSIGN_OR_RETURN(e.model, train_model(std::move(shapes), features, {.metrics = MetricSet::kDescriptors, .threads = threads}, &metrics));
  const Model& m = e.model;
  const int functions = static_cast<int>(m.function_names.size());
  const std::vector<int> families = metric_families(m.metric_names);
  std::vector<int> all(m.size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);

  // Equal weights: every metric normalized by its σ.
  {
    ConsistencyWeights equal = m.weights;
    for (Eigen::Index k = 0; k < equal.weight.size(); ++k) equal.weight(k) = equal.sigma(k) > 0 ? 1.0 / equal.sigma(k) : 0.0;
    TS_ASSIGN_OR_RETURN(Eigen::MatrixXd average, combine_metrics(metrics, equal));
    e.tcf_equal_weights = total_consistency(function_consistency(average, m.labels, functions));
  }

  // Table 7.10: weights learned on a subset of mouths, TCF of the resulting D_f on all teeth.
  const std::vector<std::string> subsets = {"ABCDEF", "BCDEF", "ACDEF", "ABDEF", "ABCEF", "ABCDF", "ABCDE", "ABC", "DEF", "ACE", "BDF", "DF"};
  // (Those of `synth teeth`'s mouths A–F: a subset whose sides are not all in the data is skipped.)
  auto has_style = [&](const std::string& name) { return std::find(m.style_names.begin(), m.style_names.end(), name) != m.style_names.end(); };
  for (const std::string& mouths : subsets) {
    std::set<std::string> styles;
    for (char c : mouths) styles.insert(std::string(1, c)), styles.insert(std::string(1, static_cast<char>(std::tolower(c))));
    if (!std::all_of(styles.begin(), styles.end(), has_style)) continue;
    const std::vector<int> idx = shapes_of(m, styles);
    std::vector<ShapeLabel> labels;
    for (int i : idx) labels.push_back(m.labels[static_cast<std::size_t>(i)]);
    TS_ASSIGN_OR_RETURN(ConsistencyWeights w, consistency_weights(submatrices(metrics, idx, idx), labels, functions, families));
    TS_ASSIGN_OR_RETURN(Eigen::MatrixXd d, combine_metrics(metrics, w));
    std::string name;
    for (char c : mouths) name += std::string(1, c) + static_cast<char>(std::tolower(c));
    e.subset_tcf.emplace_back(name, total_consistency(function_consistency(d, m.labels, functions)));
  }

  // A new patient: each style in turn sorted as one new style, its labels unknown but its
  // style, against the others, with the metrics `train` would learn on the others alone (the
  // label metric, over eq. 7.5's D_f).
  for (std::size_t q = 0; q < m.style_names.size(); ++q) {
    std::set<std::string> others;
    for (const std::string& s : m.style_names) {
      if (s != m.style_names[q]) others.insert(s);
    }
    const std::vector<int> library = shapes_of(m, others);
    std::vector<ShapeLabel> library_labels;
    for (int i : library) library_labels.push_back(m.labels[static_cast<std::size_t>(i)]);
    TS_ASSIGN_OR_RETURN(ConsistencyWeights w, consistency_weights(submatrices(metrics, library, library), library_labels, functions, families));
    TS_ASSIGN_OR_RETURN(LabelMetric label, learn_label_metric(submatrices(metrics, library, library), library_labels, w));
    TS_ASSIGN_OR_RETURN(Eigen::MatrixXd function_d, side_distances(metrics, label.function));
    TS_ASSIGN_OR_RETURN(Eigen::MatrixXd style_d, side_distances(metrics, label.style));
    std::vector<ShapeLabel> known = m.labels;
    for (ShapeLabel& l : known) {
      if (l.style == static_cast<int>(q)) l.function = kUnknownLabel;
    }
    TS_ASSIGN_OR_RETURN(SortResult sorted, sort_shapes(function_d, style_d, known, static_cast<int>(m.style_names.size()), functions));
    RunMismatch run;
    run.style = static_cast<int>(q);
    run.confusion.assign(static_cast<std::size_t>(functions) * static_cast<std::size_t>(functions), 0);
    for (std::size_t i = 0; i < m.size(); ++i) {
      if (known[i].complete()) continue;
      const int truth = m.labels[i].function, got = sorted.labels[i].function;
      ++run.confusion[static_cast<std::size_t>(truth) * static_cast<std::size_t>(functions) + static_cast<std::size_t>(got)];
      run.function_wrong += got != truth;
      run.total += got != truth;
    }
    e.new_patient.push_back(std::move(run));
  }

  // Replacement: each style in turn is the patient, the other styles the library (the queried
  // style is excluded from training, §7.3.2); every function in turn is missing.
  const std::vector<ReplacementStrategy> strategies = {ReplacementStrategy::kAverage, ReplacementStrategy::kWeighted, ReplacementStrategy::kBest};
  for (ReplacementStrategy s : strategies) e.replacement.push_back({strategy_name(s)});
  e.replacement.push_back({"true"});
  for (std::size_t q = 0; q < m.style_names.size(); ++q) {
    const std::string& patient_style = m.style_names[q];
    std::set<std::string> others;
    for (const std::string& s : m.style_names) {
      if (s != patient_style) others.insert(s);
    }
    const std::vector<int> library = shapes_of(m, others), patient = shapes_of(m, {patient_style});
    std::vector<ShapeLabel> library_labels;
    for (int i : library) library_labels.push_back(m.labels[static_cast<std::size_t>(i)]);
    TS_ASSIGN_OR_RETURN(ConsistencyWeights w, consistency_weights(submatrices(metrics, library, library), library_labels, functions, families));
    TS_ASSIGN_OR_RETURN(Eigen::MatrixXd d_library, combine_metrics(submatrices(metrics, library, library), w));
    TS_ASSIGN_OR_RETURN(Eigen::MatrixXd d_patient, combine_metrics(submatrices(metrics, patient, library), w));
    const Eigen::MatrixXd cs = function_consistency(d_library, library_labels, functions);
    std::set<std::string> expected;
    for (const std::string& c : counterparts(patient_style)) {
      if (has_style(c)) expected.insert(c);
    }
    if (expected.empty()) continue;  // no counterpart in the data to expect as the donor
    for (std::size_t missing_row = 0; missing_row < patient.size(); ++missing_row) {
      const int missing = m.labels[static_cast<std::size_t>(patient[missing_row])].function;
      std::vector<int> rows, patient_functions;
      for (std::size_t r = 0; r < patient.size(); ++r) {
        if (r == missing_row) continue;
        rows.push_back(static_cast<int>(r));
        patient_functions.push_back(m.labels[static_cast<std::size_t>(patient[r])].function);
      }
      Eigen::MatrixXd to_library(static_cast<Eigen::Index>(rows.size()), d_patient.cols());
      for (std::size_t r = 0; r < rows.size(); ++r) to_library.row(static_cast<Eigen::Index>(r)) = d_patient.row(rows[r]);
      // The report's example: style B missing 6M for `synth teeth`, else the first query.
      const bool example = e.example_rankings.empty() && (patient_style.size() == 1 ? q == 2 && missing == 1 : missing_row == 0);
      for (std::size_t k = 0; k <= strategies.size(); ++k) {
        Result<std::vector<ReplacementCandidate>> ranked =
            k < strategies.size() ? rank_replacements(to_library, patient_functions, library_labels, cs, missing, strategies[k])
                                  : true_replacement_ranking(d_patient.row(static_cast<Eigen::Index>(missing_row)).transpose(), library_labels, missing);
        TS_RETURN_IF_ERROR(ranked.status());
        ReplacementScore& score = e.replacement[k];
        ++score.queries;
        if (!ranked->empty() && expected.count(m.style_names[static_cast<std::size_t>(ranked->front().style)])) ++score.top_is_counterpart;
        if (example) {
          std::vector<std::pair<std::string, double>> list;
          for (const ReplacementCandidate& c : *ranked) list.emplace_back(m.style_names[static_cast<std::size_t>(c.style)], c.score);
          e.example_rankings.emplace_back(score.strategy, std::move(list));
          e.example_style = patient_style;
          e.example_function = m.function_names[static_cast<std::size_t>(missing)];
        }
      }
    }
  }
  return e;
}

int cmd_experiment_teeth(const std::string& manifest, unsigned threads, bool quiet, bool json, const std::optional<TeethReportPlace>& report) {
  std::vector<FeatureVerdict> verdicts;
  auto shapes = labelled_features(manifest, teeth_features(), threads, quiet, &verdicts);
  if (!shapes.ok()) return fail(shapes.status());
  auto e = teeth_experiment(std::move(*shapes), teeth_features(), threads);
  if (!e.ok()) return fail(e.status());
  e->verdicts = std::move(verdicts);
  if (report) {
    if (Status st = write_teeth_report(report->dir, {.experiment = &*e, .data = report->data, .command = report->command}); !st.ok()) return fail(st);
  }
  const Model& m = e->model;
  const double tcf = total_consistency(m.function_consistency);
  int new_patient_right = 0, new_patient_crowns = 0;
  for (const RunMismatch& r : e->new_patient) {
    for (int c : r.confusion) new_patient_crowns += c;
    new_patient_right += -r.function_wrong;
  }
  new_patient_right += new_patient_crowns;
  if (json) {
    nlohmann::json subsets = nlohmann::json::array(), replacement = nlohmann::json::array(), weights = nlohmann::json::array();
    for (const auto& [name, value] : e->subset_tcf) subsets.push_back({{"training", name}, {"tcf", value}});
    for (const ReplacementScore& r : e->replacement) {
      replacement.push_back({{"strategy", r.strategy}, {"queries", r.queries}, {"top_is_counterpart", r.top_is_counterpart}});
    }
    for (std::size_t k = 0; k < m.metric_names.size(); ++k) {
      const double t = m.weights.tcf(static_cast<Eigen::Index>(k));
      weights.push_back({{"name", m.metric_names[k]}, {"tcf", std::isnan(t) ? nlohmann::json() : nlohmann::json(t)},
                         {"weight", m.weights.weight(static_cast<Eigen::Index>(k)) * m.weights.sigma(static_cast<Eigen::Index>(k))}});
    }
    print_json({{"version", 1}, {"experiment", "teeth"}, {"teeth", m.size()}, {"tcf_consistency_weighted", tcf},
                {"tcf_equal_weights", e->tcf_equal_weights}, {"metrics", weights}, {"subsets", subsets}, {"replacement", replacement},
                {"new_patient", {{"crowns", new_patient_crowns}, {"tooth_type_right", new_patient_right}}}});
    return 0;
  }
  std::printf("teeth: %zu crowns, %zu styles × %zu functions, %zu metrics\n", m.size(), m.style_names.size(), m.function_names.size(),
              m.metric_names.size());
  std::printf("TCF of D_f: consistency-weighted %.2f, equal weights %.2f\n\n", tcf, e->tcf_equal_weights);
  std::printf("each style in turn a new patient, sorted against the others (weights learned on them): %d of %d tooth types right\n\n",
              new_patient_right, new_patient_crowns);
  std::printf("TCF on all teeth when the weights are learned on a subset (Table 7.10 form)\n");
  for (const auto& [name, value] : e->subset_tcf) std::printf("  %-14s %8.2f\n", name.c_str(), value);
  std::printf("\nreplacement queries (each style as the patient, each function missing): top candidate is the\n"
              "mirror side or the duplicate mouth\n");
  for (const ReplacementScore& r : e->replacement) {
    std::printf("  %-9s %3d / %3d  (%.0f %%)\n", r.strategy.c_str(), r.top_is_counterpart, r.queries, 100.0 * r.top_is_counterpart / std::max(1, r.queries));
  }
  return 0;
}

}  // namespace turnstyle::cli
