// Crash recovery: the host runs in a child process that is SIGKILLed at random points while
// the scanner simulator streams scans to it over a socket; each restart reopens the journal.
// Every scan the host acknowledged as stored must be in the journal, intact.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <map>
#include <thread>

#include <doctest/doctest.h>

#include "turnstyle/base/random.h"
#include "turnstyle/bridge/journal.h"
#include "turnstyle/bridge/link.h"
#include "turnstyle/bridge/session.h"

using namespace turnstyle;
using namespace turnstyle::bridge;
namespace fs = std::filesystem;

namespace {

/// The host: receives into the journal until killed.
[[noreturn]] void run_host(SocketLink link, const fs::path& journal_path) {
  auto journal = Journal::open(journal_path);
  if (!journal.ok()) _exit(3);
  ScanReceiver receiver(*journal, {});
  const auto start = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - start < std::chrono::seconds(120)) {
    if (!receiver.poll(link).ok()) _exit(4);
    std::this_thread::sleep_for(std::chrono::microseconds(50));
  }
  _exit(0);
}

}  // namespace

TEST_CASE("crash recovery: SIGKILL the host at random points, every acknowledged scan survives intact") {
  const fs::path path = fs::temp_directory_path() / ("turnstyle_crash_" + std::to_string(::getpid()) + ".journal");
  fs::remove(path);
  Rng rng(9);
  std::map<std::uint64_t, std::vector<std::uint8_t>> sent;
  ScanSender sender({.chunk_bytes = 8192, .timeout_steps = 20, .max_attempts = 1000000});
  for (std::uint64_t id = 1; id <= 60; ++id) {
    sent[id] = std::vector<std::uint8_t>(1 + rng.below(150000));
    for (auto& b : sent[id]) b = static_cast<std::uint8_t>(rng.below(256));
    sender.enqueue(id, PayloadFormat::kDraco, sent[id]);
  }
  int kills = 0;
  for (int round = 0; round < 40 && !sender.idle(); ++round) {
    auto ends = SocketLink::pair();
    REQUIRE(ends.ok());
    const pid_t pid = ::fork();
    REQUIRE(pid >= 0);
    if (pid == 0) {
      ::close(ends->first.release());
      run_host(std::move(ends->second), path);
    }
    ::close(ends->second.release());
    SocketLink device = std::move(ends->first);
    // Stream for a random number of polls (the sender moves at most one frame per poll, so
    // twelve short rounds cannot finish 60 scans whatever the machine's speed), then kill the
    // host mid-flight; from round 12 on, stream until done.
    const bool last = round >= 12;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    const std::uint64_t polls = last ? ~std::uint64_t{0} : 10 + rng.below(50);
    for (std::uint64_t p = 0; p < polls && !sender.idle() && std::chrono::steady_clock::now() < deadline; ++p) {
      sender.poll(device);
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
    ::kill(pid, SIGKILL);
    int status = 0;
    ::waitpid(pid, &status, 0);
    kills += WIFSIGNALED(status);
    // After each kill: every scan acknowledged so far is in the journal and intact.
    auto contents = read_journal(path);
    REQUIRE(contents.ok());
    std::map<std::uint64_t, const JournalRecord*> journaled;
    for (const JournalRecord& r : contents->records) journaled[r.scan_id] = &r;
    for (const auto& [id, bytes] : sent) {
      if (sender.outcome(id) != ScanOutcome::kStored) continue;
      REQUIRE(journaled.count(id) == 1);
      CHECK(journaled[id]->payload == bytes);
    }
  }
  MESSAGE(kills, " host processes killed");
  CHECK(kills >= 10);
  REQUIRE(sender.idle());
  for (const auto& [id, bytes] : sent) CHECK(sender.outcome(id) == ScanOutcome::kStored);
  auto contents = read_journal(path);
  REQUIRE(contents.ok());
  std::map<std::uint64_t, int> count;
  for (const JournalRecord& r : contents->records) {
    ++count[r.scan_id];
    CHECK(r.payload == sent.at(r.scan_id));
  }
  CHECK(count.size() == sent.size());
  for (const auto& [id, n] : count) CHECK(n == 1);  // a scan journaled just before a kill is not stored twice
  fs::remove(path);
}
