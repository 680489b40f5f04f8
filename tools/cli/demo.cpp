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

#include "cli.h"
#include "experiments.h"
#include "report.h"
#include "turnstyle/bridge/journal.h"
#include "turnstyle/bridge/link.h"
#include "turnstyle/bridge/session.h"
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
Result<std::vector<TrainingShape>> transferred_features(Transfer& t, const FeatureOptions& options, unsigned threads, bool quiet) {
  TS_ASSIGN_OR_RETURN(std::vector<ShapeFeatures> features, payload_features(t.names, t.payloads, options, threads, quiet));
  for (std::size_t i = 0; i < features.size(); ++i) t.shapes[i].features = std::move(features[i]);
  return std::move(t.shapes);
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
  auto chess = transferred_features(*chess_link, chess_options, *threads, quiet);
  if (!chess.ok()) return fail(chess.status());
  report.timings.emplace_back("chess: decode + prepare + outline + descriptors", seconds_since(t));
  t = std::chrono::steady_clock::now();
  auto teeth = transferred_features(*teeth_link, teeth_options, *threads, quiet);
  if (!teeth.ok()) return fail(teeth.status());
  report.timings.emplace_back("teeth: decode + prepare + descriptors", seconds_since(t));

  t = std::chrono::steady_clock::now();
  Progress progress("experiments", 3, quiet);
  auto outline = chess_experiment(*chess, chess_options, MetricSet::kOutline, *threads);
  if (!outline.ok()) return fail(outline.status());
  progress.tick();
  auto three_d = chess_experiment(std::move(*chess), chess_options, MetricSet::kDescriptors, *threads);
  if (!three_d.ok()) return fail(three_d.status());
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
  std::printf("chess sorting, mean mismatches per run of %zu (thesis: outline 17.6/10.4/11.2, multi-step 14.8/8.7/9.6)\n",
              report.chess_outline.single.size());
  line("outline curves, single-step", report.chess_outline.single);
  line("outline curves, multi-step", report.chess_outline.multistep);
  line("3D descriptors, single-step", report.chess_3d.single);
  line("3D descriptors, multi-step", report.chess_3d.multistep);
  std::printf("teeth: TCF of D_f %.1f (equal weights %.1f); replacement top candidate is the mirror or duplicate:\n",
              total_consistency(report.teeth.model.function_consistency), report.teeth.tcf_equal_weights);
  for (const ReplacementScore& s : report.teeth.replacement) std::printf("  %-9s %3d / %d\n", s.strategy.c_str(), s.top_is_counterpart, s.queries);
  std::printf("report: %s\n", (report_dir / "index.html").string().c_str());
  return 0;
}

}  // namespace turnstyle::cli
