// `turnstyle demo [--report DIR] [--quick] [--threads N] [--quiet]`: the main job on
// built-in data. Synthesizes chess sets and teeth into a temporary folder, streams every scan
// (a Draco-compressed GLB) from the scanner simulator over the bridge's loopback link into the
// host's journal, hands what arrived to the Processor, runs the chess sorting
// protocol with outline curves and with 3D descriptors, the teeth consistency and
// replacement experiments, prints a summary and writes an HTML report.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <thread>

#include "cli.h"
#include "experiments.h"
#include "report.h"
#include "turnstyle/bridge/group_decision.h"
#include "turnstyle/bridge/journal.h"
#include "turnstyle/bridge/link.h"
#include "turnstyle/bridge/session.h"
#include "turnstyle/bridge/session_loop.h"
#include "turnstyle/io/draco.h"
#include "turnstyle/io/mesh_io.h"

namespace turnstyle::cli {
namespace {

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

/// Removes the temporary folder however the demo ends.
struct TemporaryFolder {
  std::filesystem::path path;
  ~TemporaryFolder() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
};

/// The scans of a manifest sent by the scanner simulator over the loopback link (with a few
/// injected faults) to the host's receiver, which journals them: what arrives, in manifest
/// order, checked byte-exact against the files.
struct Transfer {
  std::vector<TrainingShape> shapes;  ///< labels only; features come later
  std::vector<std::vector<std::uint8_t>> payloads;
  std::vector<std::string> names;
  bridge::FaultCounts faults;
  std::uint64_t packets = 0;
};

Result<Transfer> transfer_dataset(const std::filesystem::path& manifest, const std::filesystem::path& journal_path, std::uint64_t seed) {
  TS_ASSIGN_OR_RETURN(std::vector<io::ManifestEntry> entries, io::read_manifest(manifest));
  TS_ASSIGN_OR_RETURN(bridge::Journal journal, bridge::Journal::open(journal_path));
  bridge::LoopbackLink link({.drop = 0.02, .duplicate = 0.01, .reorder = 0.01, .bit_flip = 0.01, .truncate = 0.01, .stall = 0.01, .seed = seed});
  bridge::ScanSender scanner;
  std::map<std::uint64_t, std::vector<std::uint8_t>> received;
  bridge::ScanReceiver host(journal, [&](const bridge::JournalRecord& r) {
    received[r.scan_id] = r.payload;
    return std::string();
  });
  Transfer t;
  for (std::size_t i = 0; i < entries.size(); ++i) {
    TS_ASSIGN_OR_RETURN(std::vector<std::uint8_t> bytes, io::read_file_bytes(entries[i].file, std::size_t{1} << 30));
    scanner.enqueue(i + 1, bridge::PayloadFormat::kGlb, bytes);
    t.payloads.push_back(std::move(bytes));
  }
  for (std::uint64_t step = 0; !scanner.idle(); ++step) {
    if (step > 50'000'000) return Status(ErrorCode::kTimeout, "demo: the loopback transfer did not finish");
    scanner.poll(link.device());
    TS_RETURN_IF_ERROR(host.poll(link.host()));
    link.step();
  }
  for (std::size_t i = 0; i < entries.size(); ++i) {
    if (scanner.outcome(i + 1) != bridge::ScanOutcome::kStored) {
      return Status(ErrorCode::kDeviceError, "demo: scan " + entries[i].path + " failed over the link: " + scanner.failure(i + 1));
    }
    if (received[i + 1] != t.payloads[i]) return Status(ErrorCode::kInternal, "demo: scan " + entries[i].path + " arrived altered");
    t.shapes.push_back({entries[i].path, entries[i].style, entries[i].function, {}});
    t.names.push_back(entries[i].path);
    t.payloads[i] = std::move(received[i + 1]);
  }
  t.faults = link.faults();
  t.packets = link.packets_sent();
  return t;
}

/// Features of the transferred scans, attached to their labelled shapes.
Result<std::vector<TrainingShape>> transferred_features(Transfer& t, const FeatureOptions& options, unsigned threads, bool quiet,
                                                        io::DracoWorker& draco) {
  TS_ASSIGN_OR_RETURN(std::vector<ShapeFeatures> features, payload_features(t.names, t.payloads, options, threads, quiet, &draco));
  for (std::size_t i = 0; i < features.size(); ++i) t.shapes[i].features = std::move(features[i]);
  return std::move(t.shapes);
}

/// The label a name like "set03_rook.glb" or "A_6M.glb" carries: "set03/rook", "A/6M".
std::string label_in_name(const std::string& name) {
  const std::string stem = std::filesystem::path(name).stem().string();
  const std::size_t cut = stem.find('_');
  return cut == std::string::npos ? stem : stem.substr(0, cut) + "/" + stem.substr(cut + 1);
}

/// A live group: `scans` (index into the transfer) streamed by the simulator through the
/// loopback link into a SessionLoop with the Processor of `model`, as one group named `name`,
/// decided with `decisions` when it ends.
Result<LiveGroup> live_group(const std::filesystem::path& journal_path, std::shared_ptr<const Model> model, const Transfer& t,
                             const std::vector<std::size_t>& scans, const std::string& name, const bridge::GroupDecisions& decisions,
                             std::string title, io::DracoWorker& draco) {
  LiveGroup g;
  g.title = std::move(title);
  TS_ASSIGN_OR_RETURN(bridge::Journal journal, bridge::Journal::open(journal_path));
  bridge::LoopbackLink link;
  bridge::ScanSender scanner;
  for (std::size_t k = 0; k < scans.size(); ++k) {
    scanner.enqueue(k + 1, bridge::PayloadFormat::kGlb, t.payloads[scans[k]], 1);
    g.names.push_back(t.names[scans[k]]);
  }
  scanner.end_group(1, name);
  const Processor processor(model);
  std::map<std::uint64_t, std::string> lines;
  auto last_result = std::chrono::steady_clock::now();
  bridge::SessionLoopOptions lo;
  lo.workers = 2;
  lo.decide = [&](const bridge::SessionGroup& group) { return bridge::group_decision_lines(group, *model, decisions); };
  lo.on_decision = [&](std::uint64_t, const std::string& json) {
    g.decisions.push_back(json);
    g.decision_ms = 1000 * seconds_since(last_result);
  };
  bridge::SessionLoop loop(
      journal, link.host(), [&](const bridge::JournalRecord& r) { return bridge::process_scan(r, processor, draco.read_options()); },
      [&](std::uint64_t id, const std::string& json) {
        lines[id] = json;
        last_result = std::chrono::steady_clock::now();
      },
      lo);
  const std::size_t expected = (decisions.sort ? 1 : 0) + decisions.replace.size();
  const auto start = std::chrono::steady_clock::now();
  while (g.decisions.size() < expected) {
    scanner.poll(link.device());
    TS_RETURN_IF_ERROR(loop.poll());
    link.step();
    if (seconds_since(start) > 1800) return Status(ErrorCode::kTimeout, "demo: the live group session did not finish");
    // SessionLoop::run's pause between polls: spinning here took a core from the two workers.
    std::this_thread::sleep_for(std::chrono::microseconds(lo.idle_sleep_us));
  }
  for (const auto& [id, line] : lines) {
    g.scan_lines.push_back(line);
    const nlohmann::json j = nlohmann::json::parse(line);
    if (j.contains("error")) return Status(ErrorCode::kInternal, "demo: live scan " + g.names[id - 1] + ": " + j["error"].get<std::string>());
    g.classified_right += label_in_name(g.names[id - 1]) == j["style"].get<std::string>() + "/" + j["function"].get<std::string>();
  }
  const nlohmann::json d = nlohmann::json::parse(g.decisions.front());
  if (d.contains("error")) return Status(ErrorCode::kInternal, "demo: live group decision: " + d["error"].get<std::string>());
  for (const auto& a : d.value("assignments", d.value("functions", nlohmann::json::array()))) {
    const std::string truth = label_in_name(g.names[a["scan_id"].get<std::size_t>() - 1]);
    const std::string got = a.contains("style") ? a["style"].get<std::string>() + "/" + a["function"].get<std::string>()
                                                : truth.substr(0, truth.find('/')) + "/" + a["function"].get<std::string>();
    g.sorted_right += truth == got;
  }
  if (!decisions.sort) {  // a replacement: its sort labels by function (the patient's style is the group's)
    g.classified_right = 0;
    for (const auto& [id, line] : lines) {
      const std::string truth = label_in_name(g.names[id - 1]);
      g.classified_right += truth.substr(truth.find('/') + 1) == nlohmann::json::parse(line)["function"].get<std::string>();
    }
  }
  return g;
}

/// A copy of `shapes` keeping only what `options` computes (the live model's processor then
/// computes no more than its metrics need).
std::vector<TrainingShape> restricted(const std::vector<TrainingShape>& shapes, const std::vector<std::size_t>& which, const FeatureOptions& options) {
  std::vector<TrainingShape> out;
  for (std::size_t i : which) {
    TrainingShape s = shapes[i];
    if (!options.descriptors) s.features.descriptors.reset();
    if (!options.outline) s.features.outline.reset();
    if (!options.spectral) {
      s.features.shape_dna.reset();
      s.features.adf_signature.reset();
    }
    out.push_back(std::move(s));
  }
  return out;
}

/// The demo's live session: a chess group of unknown styles sorted (trained on the first set
/// and every pawn, the thesis's protocol, outline curves), and a patient (mouth A without its
/// 6M and 1I) whose missing crowns are replaced from a library of the other mouths.
Result<std::vector<LiveGroup>> live_session(const std::filesystem::path& dir, const std::vector<TrainingShape>& chess, const Transfer& chess_link,
                                            const std::vector<TrainingShape>& teeth, const Transfer& teeth_link, const FeatureOptions& teeth_options,
                                            unsigned threads, io::DracoWorker& draco) {
  std::vector<LiveGroup> out;
  FeatureOptions outline_only = FeatureOptions{};
  outline_only.descriptors = false;
  std::vector<std::size_t> train, queries;
  for (std::size_t i = 0; i < chess.size(); ++i) {
    (chess[i].style == chess.front().style || chess[i].function == "pawn" ? train : queries).push_back(i);
  }
  TS_ASSIGN_OR_RETURN(Model chess_model, train_model(restricted(chess, train, outline_only), outline_only, {.metrics = MetricSet::kOutline, .threads = threads}));
  TS_ASSIGN_OR_RETURN(LiveGroup sorted, live_group(dir / "live_chess.journal", std::make_shared<const Model>(std::move(chess_model)), chess_link, queries,
                                                   "", {.sort = true},
                                                   std::to_string(queries.size()) + " chess pieces of unknown sets, trained on " +
                                                       chess.front().style + " and every pawn (outline curves)",
                                                   draco));
  out.push_back(std::move(sorted));
  std::vector<std::size_t> library, patient;
  for (std::size_t i = 0; i < teeth.size(); ++i) {
    if (teeth[i].style != "A") library.push_back(i);
    else if (teeth[i].function != "6M" && teeth[i].function != "1I") patient.push_back(i);
  }
  TS_ASSIGN_OR_RETURN(Model teeth_model, train_model(restricted(teeth, library, teeth_options), teeth_options, {.metrics = MetricSet::kDescriptors, .threads = threads}));
  TS_ASSIGN_OR_RETURN(LiveGroup replaced, live_group(dir / "live_teeth.journal", std::make_shared<const Model>(std::move(teeth_model)), teeth_link, patient,
                                                     "A", {.replace = {"6M", "1I"}, .top = 3},
                                                     "patient A's " + std::to_string(patient.size()) + " crowns (6M and 1I missing) against a library of the " +
                                                         std::to_string(library.size()) + " crowns of the other mouths (3D descriptors)",
                                                     draco));
  out.push_back(std::move(replaced));
  return out;
}

}  // namespace

int cmd_demo(const std::vector<std::string>& argv) {
  auto args = parse_args(argv, {"--report", "--threads"}, {"--quiet", "--quick"});
  if (!args.ok()) return usage_error(args.status().message());
  if (!args->positional.empty()) return usage_error("demo takes no positional arguments");
  auto threads = threads_flag(*args);
  if (!threads.ok()) return fail(threads.status());
  const bool quiet = args->has("--quiet"), quick = args->has("--quick");
  const std::filesystem::path report_dir = args->value("--report").value_or("turnstyle-report");
  const TemporaryFolder data{std::filesystem::temp_directory_path() / ("turnstyle-demo-" + std::to_string(::getpid()))};
  const auto start = std::chrono::steady_clock::now();
  DemoReport report;
  report.command = std::string("turnstyle demo") + (quick ? " --quick" : "");
  // As serve: one Draco decoder process for every scan, forked before the heap holds any
  // scan's freed arrays (io::DracoWorker::start).
  io::DracoWorker draco;
  (void)draco.start();  // a failed fork is reported again by the first decode

  auto t = std::chrono::steady_clock::now();
  const int sets = quick ? 5 : 9;
  auto chess_files = write_chess_dataset(data.path / "chess", 1, sets);
  if (!chess_files.ok()) return fail(chess_files.status());
  auto teeth_files = write_teeth_dataset(data.path / "teeth", 1);
  if (!teeth_files.ok()) return fail(teeth_files.status());
  report.timings.emplace_back("synthesize " + std::to_string(chess_files->size()) + " chess pieces and " + std::to_string(teeth_files->size()) +
                                  " teeth (Draco GLB)",
                              seconds_since(t));

  // Every scan over the bridge: the scanner simulator sends it through the loopback link (a
  // few faults injected), the host journals it; then the Processor: outline curves and
  // descriptors for the chess pieces, descriptors for the teeth.
  t = std::chrono::steady_clock::now();
  auto chess_link = transfer_dataset(data.path / "chess" / "manifest.csv", data.path / "chess.journal", 11);
  if (!chess_link.ok()) return fail(chess_link.status());
  auto teeth_link = transfer_dataset(data.path / "teeth" / "manifest.csv", data.path / "teeth.journal", 12);
  if (!teeth_link.ok()) return fail(teeth_link.status());
  const std::uint64_t faults = chess_link->faults.total() + teeth_link->faults.total();
  const std::uint64_t packets = chess_link->packets + teeth_link->packets;
  report.timings.emplace_back("scanner → host over the loopback bridge (" + std::to_string(packets) + " packets, " + std::to_string(faults) +
                                  " injected faults recovered), journaled",
                              seconds_since(t));
  t = std::chrono::steady_clock::now();
  FeatureOptions chess_options;
  FeatureOptions teeth_options = teeth_features();
  if (quick) chess_options.descriptor_base_points = teeth_options.descriptor_base_points = 300;
  auto chess = transferred_features(*chess_link, chess_options, *threads, quiet, draco);
  if (!chess.ok()) return fail(chess.status());
  report.timings.emplace_back("chess: decode + prepare + outline + descriptors", seconds_since(t));
  t = std::chrono::steady_clock::now();
  auto teeth = transferred_features(*teeth_link, teeth_options, *threads, quiet, draco);
  if (!teeth.ok()) return fail(teeth.status());
  report.timings.emplace_back("teeth: decode + prepare + descriptors", seconds_since(t));

  // The live session with groups: scans streamed into the session loop, decided per group.
  t = std::chrono::steady_clock::now();
  auto live = live_session(data.path, *chess, *chess_link, *teeth, *teeth_link, teeth_options, *threads, draco);
  if (!live.ok()) return fail(live.status());
  report.live = std::move(*live);
  report.timings.emplace_back("live session: " + std::to_string(report.live[0].names.size() + report.live[1].names.size()) +
                                  " scans in 2 groups through the session loop, sorted and replaced per group",
                              seconds_since(t));
  t = std::chrono::steady_clock::now();
  Progress progress("experiments", 3, quiet);
  // Weights from each run's training labels (the unknowns' labels never reach D_f), as
  // `experiment chess` does by default; the thesis's §7.5.6 setting is `--weights all` there.
  auto outline = chess_experiment(*chess, chess_options, MetricSet::kOutline, *threads, ChessWeights::kTrainingLabels);
  if (!outline.ok()) return fail(outline.status());
  progress.tick();
  auto three_d = chess_experiment(std::move(*chess), chess_options, MetricSet::kDescriptors, *threads, ChessWeights::kTrainingLabels);
  if (!three_d.ok()) return fail(three_d.status());
  auto outline_distances = label_free_distances(outline->model, outline->metrics);
  if (!outline_distances.ok()) return fail(outline_distances.status());
  report.outline_distances = std::move(*outline_distances);
  progress.tick();
  auto teeth_result = teeth_experiment(std::move(*teeth), teeth_options, *threads);
  if (!teeth_result.ok()) return fail(teeth_result.status());
  progress.tick();
  progress.done();
  report.timings.emplace_back("train, sort (" + std::to_string(outline->single.size()) + " runs × single/multi-step × 2 metrics), teeth consistency + replacement",
                              seconds_since(t));
  t = std::chrono::steady_clock::now();
  auto reeb = tentacles_reeb_figure(0.5);
  if (!reeb.ok()) return fail(reeb.status());
  report.reeb = std::move(*reeb);
  report.timings.emplace_back("Reeb graph of the ADF on the tentacles shape (eigenpairs, ADF, sweep)", seconds_since(t));
  report.chess_outline = std::move(*outline);
  report.chess_3d = std::move(*three_d);
  report.teeth = std::move(*teeth_result);
  report.timings.emplace_back("total", seconds_since(start));

  if (Status s = write_report(report_dir, report); !s.ok()) return fail(s);

  auto line = [](const char* what, const std::vector<RunMismatch>& runs) {
    const Eigen::Vector3d m = mean_mismatches(runs);
    std::printf("  %-34s %5.1f total %5.1f function %5.1f style\n", what, m(0), m(1), m(2));
  };
  std::printf("turnstyle demo: %zu chess pieces (%d sets), %zu teeth (12 styles), %.1f s\n", report.chess_outline.model.size(), sets,
              report.teeth.model.size(), report.timings.back().second);
  std::printf("bridge: every scan sent over the loopback link and journaled; %llu packets, %llu injected faults recovered\n",
              static_cast<unsigned long long>(packets), static_cast<unsigned long long>(faults));
  const std::size_t pieces = report.chess_outline.model.size(), functions = report.chess_outline.model.function_names.size();
  const std::size_t unknowns = pieces - (pieces / functions + functions - 1);  // all but one set and one function
  std::printf("chess sorting, weights from each run's training labels, mean mismatches over %zu runs of %zu unknown pieces each "
              "(thesis, 32 unknowns: outline 17.6/10.4/11.2, multi-step 14.8/8.7/9.6)\n",
              report.chess_outline.single.size(), unknowns);
  line("outline curves, single-step", report.chess_outline.single);
  line("outline curves, multi-step", report.chess_outline.multistep);
  line("3D descriptors, single-step", report.chess_3d.single);
  line("3D descriptors, multi-step", report.chess_3d.multistep);
  std::printf("teeth: TCF of D_f %.1f (equal weights %.1f); replacement top candidate is the mirror or duplicate:\n",
              total_consistency(report.teeth.model.function_consistency), report.teeth.tcf_equal_weights);
  for (const ReplacementScore& s : report.teeth.replacement) std::printf("  %-9s %3d / %d\n", s.strategy.c_str(), s.top_is_counterpart, s.queries);
  const LiveGroup& ls = report.live[0];
  const LiveGroup& lr = report.live[1];
  std::printf("live session, group decisions (%.1f and %.1f ms after each group's last scan):\n", ls.decision_ms, lr.decision_ms);
  std::printf("  group_sort of %zu chess pieces: %d right (each scan's own labels: %d)\n", ls.names.size(), ls.sorted_right, ls.classified_right);
  const nlohmann::json donor = nlohmann::json::parse(lr.decisions.front());
  std::printf("  group_replace for patient A: tooth types %d / %zu right; missing 6M: %s first\n", lr.sorted_right, lr.names.size(),
              donor.value("candidates", nlohmann::json::array()).empty() ? "none" : donor["candidates"][0]["path"].get<std::string>().c_str());
  std::printf("report: %s\n", (report_dir / "index.html").string().c_str());
  return 0;
}

}  // namespace turnstyle::cli
