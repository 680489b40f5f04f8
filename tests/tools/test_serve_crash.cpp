// Crash safety of the real program: `turnstyle serve --link-fd 3` runs as a child process with
// one end of a socket pair as its scanner link, the scanner (ScanSender) streams scans from this
// process, and the child is SIGKILLed at random points, then started again on the same journal.
// After every kill, every scan the scanner saw acknowledged as stored is in the journal, byte-
// exact; the next session appends after the recovered tail (the intact prefix is unchanged).
// CI kills TURNSTYLE_SERVE_KILLS = 20 times (default); tools/bench/serve_kills.sh runs 100.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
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

/// Starts `turnstyle serve --link-fd 3 --journal PATH` with `host` as its descriptor 3.
pid_t start_serve(SocketLink& host, const fs::path& journal) {
  const pid_t pid = ::fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    const int fd = host.release();
    if (::dup2(fd, 3) < 0) _exit(120);
    ::fcntl(3, F_SETFD, 0);  // inherited across exec
    const int null = ::open("/dev/null", O_WRONLY);
    ::dup2(null, 1), ::dup2(null, 2);
    ::execl(TURNSTYLE_CLI_PATH, TURNSTYLE_CLI_PATH, "serve", "--link-fd", "3", "--journal", journal.c_str(), "--workers", "2",
            static_cast<char*>(nullptr));
    _exit(121);
  }
  return pid;
}

std::vector<std::uint8_t> file_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

}  // namespace

TEST_CASE("serve: SIGKILLed at random points, every scan acknowledged before a kill replays byte-exact and the next session appends") {
  const int kills = std::getenv("TURNSTYLE_SERVE_KILLS") ? std::atoi(std::getenv("TURNSTYLE_SERVE_KILLS")) : 20;
  REQUIRE(kills >= 1);
  const fs::path path = fs::temp_directory_path() / ("turnstyle_serve_kill_" + std::to_string(::getpid()) + ".journal");
  fs::remove(path);
  Rng rng(21);
  std::map<std::uint64_t, std::vector<std::uint8_t>> sent;
  // The sender moves at most one frame per poll and a scan takes at least three (BEGIN, a
  // chunk, END), so with at most 60 polls of streaming per round no round before the last can
  // send them all.
  const std::uint64_t scans = static_cast<std::uint64_t>(kills) * 20 + 10;
  ScanSender sender({.chunk_bytes = 8192, .timeout_steps = 20, .max_attempts = 1000000});
  for (std::uint64_t id = 1; id <= scans; ++id) {
    sent[id] = std::vector<std::uint8_t>(1 + rng.below(20000));
    for (auto& b : sent[id]) b = static_cast<std::uint8_t>(rng.below(256));
    sender.enqueue(id, PayloadFormat::kAuto, sent[id]);
  }
  auto stored = [&] {
    std::uint64_t n = 0;
    for (const auto& [id, bytes] : sent) n += sender.outcome(id) == ScanOutcome::kStored;
    return n;
  };
  std::uint64_t signalled = 0, checked = 0;
  std::vector<std::uint8_t> intact;  // the journal's intact bytes after the previous kill
  for (int round = 0; round <= kills && !sender.idle(); ++round) {
    auto ends = SocketLink::pair();
    REQUIRE(ends.ok());
    const pid_t pid = start_serve(ends->second, path);
    ::close(ends->second.release());
    SocketLink device = std::move(ends->first);
    const bool last = round == kills;
    const auto start = std::chrono::steady_clock::now();
    auto stream = [&](auto until) {
      while (!sender.idle() && !until() && std::chrono::steady_clock::now() - start < std::chrono::seconds(120)) {
        sender.poll(device);
        std::this_thread::sleep_for(std::chrono::microseconds(100));
      }
    };
    if (last) {
      stream([] { return false; });  // to the end; the session ends when its scanner hangs up
    } else if (rng.below(4) == 0) {
      // Killed at a random time from its start: often while it opens or recovers the journal.
      const auto at = start + std::chrono::microseconds(rng.below(30000));
      stream([&] { return std::chrono::steady_clock::now() >= at; });
    } else {
      // Killed mid-stream: once this session stored a scan, a random number of polls more and a
      // random pause (inside an append, a sync or processing).
      const std::uint64_t before = stored();
      stream([&] { return stored() > before; });
      std::uint64_t polls = 1 + rng.below(60);
      stream([&] { return polls-- == 0; });
      std::this_thread::sleep_for(std::chrono::microseconds(rng.below(3000)));
    }
    if (!last) ::kill(pid, SIGKILL);
    ::close(device.release());  // the last session ends when its scanner hangs up
    int status = 0;
    ::waitpid(pid, &status, 0);
    if (last) {
      CHECK(WIFEXITED(status));
      CHECK(WEXITSTATUS(status) == 3);  // it ran; the random payloads are not meshes
    } else {
      signalled += WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL;
    }
    if (!fs::exists(path)) continue;  // killed before it created the journal
    const std::vector<std::uint8_t> now = file_bytes(path);
    auto contents = parse_journal(now);
    if (!contents.ok()) {
      // Killed while creating it: only an empty file may be left (the header is one write).
      CHECK(now.empty());
      continue;
    }
    // The session appended after the tail recovered from the previous kill.
    REQUIRE(now.size() >= intact.size());
    CHECK(std::equal(intact.begin(), intact.end(), now.begin()));
    intact.assign(now.begin(), now.begin() + static_cast<std::ptrdiff_t>(contents->valid_bytes));
    std::map<std::uint64_t, int> count;
    for (const JournalRecord& r : contents->records) {
      ++count[r.scan_id];
      CHECK(r.payload == sent.at(r.scan_id));
    }
    for (const auto& [id, bytes] : sent) {
      if (sender.outcome(id) != ScanOutcome::kStored) continue;
      CHECK(count[id] == 1);  // acknowledged: there, once
      ++checked;
    }
  }
  MESSAGE(signalled, " serve processes SIGKILLed; ", checked, " acknowledged scans checked after the kills");
  CHECK(signalled == static_cast<std::uint64_t>(kills));
  REQUIRE(sender.idle());
  for (const auto& [id, bytes] : sent) CHECK(sender.outcome(id) == ScanOutcome::kStored);
  auto final_contents = read_journal(path);
  REQUIRE(final_contents.ok());
  CHECK(final_contents->records.size() == sent.size());
  CHECK_FALSE(final_contents->torn_tail);
  fs::remove(path);
}
