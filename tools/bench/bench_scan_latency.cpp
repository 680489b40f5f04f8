// Live-session latency: a 100k-vertex chess piece as a Draco scan streamed by the simulator
// over the loopback link into SessionLoop with the real Processor, one scan at a time; measured per scan from the
// host storing it (SCAN_END verified, journaled, synced, ACKed) to its RESULT arriving at the
// scanner. The reference in the same run is the Processor alone on the decoded mesh, so the
// ratio is the session's overhead on top of the work itself.
// Usage: bench_scan_latency [SCANS] [JOURNAL_DIR] [--return-freed]
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <thread>
#include <vector>

#include "turnstyle/bridge/freed_memory.h"
#include "turnstyle/bridge/scan_result.h"
#include "turnstyle/bridge/session_loop.h"
#include "turnstyle/io/draco.h"
#include "turnstyle/io/mesh_io.h"
#include "turnstyle/synth/synthetic.h"

#include "bench_usage.h"

using namespace turnstyle;
using namespace turnstyle::bridge;
using Clock = std::chrono::steady_clock;

int main(int argc, char** argv) {
  const char* usage = "usage: bench_scan_latency [SCANS (3)] [DIR (the temporary folder)] [--return-freed]";
  bench::answer_help(argc, argv, usage);
  // As serve: freed memory kept for the next scan (--return-freed: glibc's own thresholds).
  const bool keep = !bench::take_flag(argc, argv, "--return-freed");
  if (keep && !keep_freed_memory()) std::fprintf(stderr, "note: this allocator has no freed-memory setting\n");
  const int scans = std::atoi(bench::positional(argc, argv, 1, "3", usage));
  const std::filesystem::path dir = argc > 2 ? bench::positional(argc, argv, 2, "", usage) : std::filesystem::temp_directory_path().c_str();
  // As serve: one decoder process for the session, forked when the session starts (before the
  // heap holds any scan's freed arrays).
  io::DracoWorker draco;
  if (!draco.start().ok()) return 1;
  const Mesh piece = synth::revolution_surface(synth::chess_profile(synth::ChessPiece::kQueen, synth::random_chess_style(3)), 250, 400);
  auto drc = io::encode_draco(piece);
  if (!drc.ok()) return std::fprintf(stderr, "%s\n", drc.status().to_string().c_str()), 1;
  auto decoded = io::decode_mesh(*drc);
  if (!decoded.ok()) return 1;
  const Processor processor{FeatureOptions{}};
  // Reference: the Processor alone.
  StageTimings stages;
  auto t0 = Clock::now();
  for (int i = 0; i < scans; ++i) {
    auto r = processor.process(decoded->mesh);
    if (!r.ok()) return 1;
    stages.prepare += r->timings.prepare / scans;
    stages.spectral += r->timings.spectral / scans;
    stages.outline += r->timings.outline / scans;
    stages.describe += r->timings.describe / scans;
    stages.verdict += r->timings.verdict / scans;
  }
  const double reference_ms = 1000 * std::chrono::duration<double>(Clock::now() - t0).count() / scans;
  // The stages outside the Processor, each alone: the decode (in its worker) and the result document.
  t0 = Clock::now();
  for (int i = 0; i < scans; ++i) {
    if (!io::decode_mesh(*drc).ok()) return 1;
  }
  const double decode_ms = 1000 * std::chrono::duration<double>(Clock::now() - t0).count() / scans;
  io::ReadOptions in_process;
  in_process.draco_isolation = io::DracoIsolation::kInProcess;
  t0 = Clock::now();
  for (int i = 0; i < scans; ++i) {
    if (!io::decode_mesh(*drc, io::MeshFormat::kUnknown, in_process).ok()) return 1;
  }
  const double in_process_ms = 1000 * std::chrono::duration<double>(Clock::now() - t0).count() / scans;
  double kept_ms = 0;
  {
    io::DracoWorker worker;  // started by a first decode, then timed
    io::ReadOptions kept;
    kept.draco_worker = &worker;
    if (!io::decode_mesh(*drc, io::MeshFormat::kUnknown, kept).ok()) return 1;
    t0 = Clock::now();
    for (int i = 0; i < scans; ++i) {
      if (!io::decode_mesh(*drc, io::MeshFormat::kUnknown, kept).ok()) return 1;
    }
    kept_ms = 1000 * std::chrono::duration<double>(Clock::now() - t0).count() / scans;
  }
  std::printf("stages (ms, mean of %d): decode %.0f in a kept worker (forked per decode %.0f, in process %.0f) | prepare %.0f, spectral %.0f, outline %.0f, describe %.0f, verdict %.0f\n", scans,
              kept_ms, decode_ms, in_process_ms, stages.prepare, stages.spectral, stages.outline, stages.describe, stages.verdict);

  const auto journal_path = dir / "bench_scan_latency.journal";
  std::filesystem::remove(journal_path);
  auto journal = Journal::open(journal_path);
  if (!journal.ok()) return 1;
  LoopbackLink link;
  ScanSender scanner({.chunk_bytes = kMaxChunkBytes});
  // One scan at a time (the next is sent when the last result is back): the latency of a scan,
  // not of a queue.
  scanner.enqueue(1, PayloadFormat::kDraco, *drc);
  std::vector<Clock::time_point> stored_at(static_cast<std::size_t>(scans)), result_at(static_cast<std::size_t>(scans));
  SessionLoopOptions lo;
  lo.workers = 1;
  SessionLoop loop(*journal, link.host(), [&](const JournalRecord& r) { return scan_result_json(r, processor, draco.read_options()); },
                   {}, lo);
  std::uint64_t stored = 0;
  std::size_t results = 0;
  t0 = Clock::now();
  while (results < static_cast<std::size_t>(scans)) {
    scanner.poll(link.device());
    if (!loop.poll().ok()) return 1;
    link.step();
    const auto now = Clock::now();
    while (stored < loop.stored()) stored_at[stored++] = now;
    while (results < scanner.results().size()) {
      result_at[results++] = now;
      if (results < static_cast<std::size_t>(scans)) scanner.enqueue(results + 1, PayloadFormat::kDraco, *drc);
    }
    if (now - t0 > std::chrono::minutes(10)) return std::fprintf(stderr, "timed out\n"), 1;
    // The pause SessionLoop::run makes between polls: the host's loop does not spin a core
    // that the Processor's stages need.
    std::this_thread::sleep_for(std::chrono::microseconds(lo.idle_sleep_us));
  }
  const double total_s = std::chrono::duration<double>(Clock::now() - t0).count();
  double sum_ms = 0, worst_ms = 0;
  for (int i = 0; i < scans; ++i) {
    const double ms = 1000 * std::chrono::duration<double>(result_at[static_cast<std::size_t>(i)] - stored_at[static_cast<std::size_t>(i)]).count();
    sum_ms += ms;
    worst_ms = std::max(worst_ms, ms);
  }
  // A session's first scan also grows its worker's allocator arena; the later ones reuse it.
  const double first_ms = 1000 * std::chrono::duration<double>(result_at[0] - stored_at[0]).count();
  const double later_ms = scans > 1 ? (sum_ms - first_ms) / (scans - 1) : first_ms;
  std::printf("%d scans of %lld vertices (Draco %.0f KB): stored → RESULT mean %.0f ms (first %.0f, later ones %.0f), worst %.0f ms; "
              "Processor alone %.0f ms; ratio latency/processor %.2f; session %.2f s in all (%.2f s per scan)\n",
              scans, static_cast<long long>(decoded->mesh.num_vertices()), drc->size() / 1024.0, sum_ms / scans, first_ms, later_ms, worst_ms,
              reference_ms, sum_ms / scans / reference_ms, total_s, total_s / scans);
  std::filesystem::remove(journal_path);
  return 0;
}
