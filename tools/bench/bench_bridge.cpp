// Loopback session benchmark: MB/s of scan payload sent by the scanner simulator, received,
// journaled (fdatasync per scan) and acknowledged; and the time from the first SCAN_END send
// to its stored ACK per scan (the journal sync dominates). The reference in the same run is
// the journal alone (appending the same payloads), so the ratio is the protocol's overhead.
// Usage: bench_bridge [SCANS] [MEGABYTES_PER_SCAN] [JOURNAL_DIR]
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <vector>

#include "turnstyle/base/random.h"
#include "turnstyle/bridge/journal.h"
#include "turnstyle/bridge/link.h"
#include "turnstyle/bridge/session.h"

#include "bench_usage.h"

using namespace turnstyle;
using namespace turnstyle::bridge;

int main(int argc, char** argv) {
  const char* usage = "usage: bench_bridge [SCANS (20)] [MB per scan (2)] [DIR (the temporary folder)]";
  bench::answer_help(argc, argv, usage);
  const int scans = std::atoi(bench::positional(argc, argv, 1, "20", usage));
  const double mb = std::atof(bench::positional(argc, argv, 2, "2", usage));
  const std::filesystem::path dir = argc > 3 ? bench::positional(argc, argv, 3, "", usage) : std::filesystem::temp_directory_path().c_str();
  const auto bytes = static_cast<std::size_t>(mb * 1024 * 1024);
  Rng rng(1);
  std::vector<std::vector<std::uint8_t>> payloads(static_cast<std::size_t>(scans), std::vector<std::uint8_t>(bytes));
  for (auto& p : payloads) {
    for (auto& b : p) b = static_cast<std::uint8_t>(rng.below(256));
  }
  const auto journal_path = dir / "bench_bridge.journal", reference_path = dir / "bench_bridge_reference.journal";
  std::filesystem::remove(journal_path);
  std::filesystem::remove(reference_path);
  using Clock = std::chrono::steady_clock;
  // Reference: the journal alone.
  auto t0 = Clock::now();
  {
    auto j = Journal::open(reference_path);
    for (int i = 0; i < scans; ++i) {
      if (!j.ok() || !j->append(static_cast<std::uint64_t>(i), PayloadFormat::kDraco, payloads[static_cast<std::size_t>(i)]).ok()) return 1;
    }
  }
  const double reference_s = std::chrono::duration<double>(Clock::now() - t0).count();
  // The session over a clean loopback link.
  auto journal = Journal::open(journal_path);
  if (!journal.ok()) return 1;
  ScanReceiver host(*journal, {});
  ScanSender scanner({.chunk_bytes = kMaxChunkBytes});
  LoopbackLink link;
  for (int i = 0; i < scans; ++i) scanner.enqueue(static_cast<std::uint64_t>(i), PayloadFormat::kDraco, payloads[static_cast<std::size_t>(i)]);
  t0 = Clock::now();
  while (!scanner.idle()) {
    scanner.poll(link.device());
    if (!host.poll(link.host()).ok()) return 1;
    link.step();
  }
  const double session_s = std::chrono::duration<double>(Clock::now() - t0).count();
  const double total_mb = mb * scans;
  std::printf("%d scans × %.1f MB: session %.3f s = %.1f MB/s received, journaled and acknowledged; journal alone %.3f s = %.1f MB/s; "
              "ratio session/journal %.2f; %.1f ms per scan\n",
              scans, mb, session_s, total_mb / session_s, reference_s, total_mb / reference_s, session_s / reference_s, 1000 * session_s / scans);
  std::filesystem::remove(journal_path);
  std::filesystem::remove(reference_path);
  return 0;
}
