// Scan transfer over the loopback link: byte-exact delivery under thousands of injected
// faults, journaling before acknowledgement, resumption after a receiver restart, and the
// journal's recovery from torn and damaged records; the threaded session loop with its bounded
// queue and back-pressure.
#include <unistd.h>
#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <stdexcept>
#include <thread>
#include <fstream>
#include <map>

#include <doctest/doctest.h>

#include "support/temp_path.h"

#include "turnstyle/base/random.h"
#include "turnstyle/bridge/freed_memory.h"
#include "turnstyle/bridge/journal.h"
#include "turnstyle/bridge/link.h"
#include "turnstyle/bridge/session.h"
#include "turnstyle/bridge/session_loop.h"
#include "turnstyle/bridge/wire_recording.h"

using namespace turnstyle;
using namespace turnstyle::bridge;
namespace fs = std::filesystem;

namespace {

fs::path temp_journal(const std::string& name) { return test::temp_path(name); }

std::vector<std::uint8_t> random_payload(Rng& rng, std::size_t max) {
  std::vector<std::uint8_t> b(1 + rng.below(max));
  for (auto& x : b) x = static_cast<std::uint8_t>(rng.below(256));
  return b;
}

/// What capture_session sent and what its capture holds.
struct CapturedSession {
  std::map<std::uint64_t, std::vector<std::uint8_t>> sent;  ///< by scan id
  std::uint64_t packets = 0, faults = 0;                     ///< captured packets, injected faults
};

/// A scanner sends `scans` random payloads (ids 1…scans, up to max_payload bytes, from `seed`)
/// to a plain receiver journaling to `journal_path`, over a loopback link with `plan`'s faults;
/// a RecordingLink on the host's side writes the wire capture to `capture`.
CapturedSession capture_session(const fs::path& capture, const fs::path& journal_path, const FaultPlan& plan, int scans,
                                std::size_t chunk_bytes, std::size_t max_payload, std::uint64_t seed) {
  CapturedSession out;
  auto journal = Journal::open(journal_path);
  REQUIRE(journal.ok());
  LoopbackLink link(plan);
  auto recording = RecordingLink::open(link.host(), capture);
  REQUIRE(recording.ok());
  ScanReceiver host(*journal, {});
  ScanSender scanner({.chunk_bytes = chunk_bytes});
  Rng rng(seed);
  for (std::uint64_t id = 1; id <= std::uint64_t(scans); ++id) {
    scanner.enqueue(id, PayloadFormat::kGlb, out.sent[id] = random_payload(rng, max_payload));
  }
  for (int step = 0; step < 100000 && !scanner.idle(); ++step) {
    scanner.poll(link.device());
    REQUIRE(host.poll(*recording).ok());
    link.step();
  }
  REQUIRE(scanner.idle());
  out.packets = recording->packets();
  out.faults = link.faults().total();
  return out;
}

}  // namespace

TEST_CASE("session: scans arrive byte-exact and journaled over a clean link") {
  const fs::path path = temp_journal("clean");
  auto journal = Journal::open(path);
  REQUIRE(journal.ok());
  std::map<std::uint64_t, std::vector<std::uint8_t>> sent, delivered;
  ScanReceiver receiver(*journal, [&](const JournalRecord& r) {
    delivered[r.scan_id] = r.payload;
    return "{\"scan\":" + std::to_string(r.scan_id) + "}";
  });
  ScanSender sender({.chunk_bytes = 8192});
  LoopbackLink link;
  Rng rng(1);
  for (std::uint64_t id = 1; id <= 12; ++id) {
    sent[id] = random_payload(rng, 100000);
    sender.enqueue(id, PayloadFormat::kGlb, sent[id]);
  }
  for (int step = 0; step < 100000 && !sender.idle(); ++step) {
    sender.poll(link.device());
    REQUIRE(receiver.poll(link.host()).ok());
    link.step();
  }
  for (int step = 0; step < 10; ++step) sender.poll(link.device()), link.step();  // collect RESULTs
  REQUIRE(sender.idle());
  CHECK(delivered == sent);
  for (const auto& [id, bytes] : sent) {
    CHECK(sender.outcome(id) == ScanOutcome::kStored);
    CHECK(sender.results().at(id) == "{\"scan\":" + std::to_string(id) + "}");
  }
  auto contents = read_journal(path);
  REQUIRE(contents.ok());
  REQUIRE(contents->records.size() == sent.size());
  for (const JournalRecord& r : contents->records) CHECK(r.payload == sent.at(r.scan_id));
  fs::remove(path);
}

TEST_CASE("session: an idle scanner PINGs, the host answers each, and unanswered PINGs count up once the host stops") {
  const fs::path path = temp_journal("ping");
  auto journal = Journal::open(path);
  REQUIRE(journal.ok());
  ScanReceiver receiver(*journal, {});
  ScanSender sender({.chunk_bytes = 8192, .ping_steps = 5});
  LoopbackLink link;
  sender.enqueue(1, PayloadFormat::kGlb, std::vector<std::uint8_t>(20000, 3));
  for (int step = 0; step < 200; ++step) {
    sender.poll(link.device());
    REQUIRE(receiver.poll(link.host()).ok());
    link.step();
  }
  REQUIRE(sender.outcome(1) == ScanOutcome::kStored);
  CHECK(sender.pings() >= 20);  // idle for most of the 200 steps, one PING per 5
  CHECK(sender.unanswered_pings() <= 1);
  // The host stops answering: every later PING goes unanswered.
  const std::uint64_t before = sender.pings();
  for (int step = 0; step < 50; ++step) sender.poll(link.device()), link.step();
  CHECK(sender.pings() == before + 10);
  CHECK(sender.unanswered_pings() >= 10);
  // It answers again: the count resets; a scan sent after PINGs is not confused by late ACKs.
  sender.enqueue(2, PayloadFormat::kGlb, std::vector<std::uint8_t>(30000, 4));
  for (int step = 0; step < 400; ++step) {
    sender.poll(link.device());
    REQUIRE(receiver.poll(link.host()).ok());
    link.step();
  }
  CHECK(sender.outcome(2) == ScanOutcome::kStored);
  CHECK(sender.unanswered_pings() <= 1);
  ScanSender quiet({.chunk_bytes = 8192});
  for (int step = 0; step < 50; ++step) quiet.poll(link.device());
  CHECK(quiet.pings() == 0);  // ping_steps 0: never
  fs::remove(path);
}

TEST_CASE("session: over 10 000 injected faults, every scan is stored byte-exact or reported failed, none corrupted or lost") {
  const fs::path path = temp_journal("faults");
  auto journal = Journal::open(path);
  REQUIRE(journal.ok());
  std::map<std::uint64_t, std::vector<std::uint8_t>> sent;
  std::map<std::uint64_t, int> deliveries;
  int corrupted = 0;
  ScanReceiver receiver(*journal, [&](const JournalRecord& r) {
    ++deliveries[r.scan_id];
    if (r.payload != sent.at(r.scan_id)) ++corrupted;
    return std::string();
  });
  LoopbackLink link({.drop = 0.08, .duplicate = 0.05, .reorder = 0.05, .bit_flip = 0.06, .truncate = 0.04, .stall = 0.05,
                     .disconnect = 0.004, .stall_steps = 9, .disconnect_steps = 15, .seed = 7});
  ScanSender sender({.chunk_bytes = 2048, .timeout_steps = 6, .max_attempts = 60});
  Rng rng(2);
  std::uint64_t id = 0;
  while (link.faults().total() < 10000 && id < 5000) {
    for (int k = 0; k < 10; ++k) {
      ++id;
      sent[id] = random_payload(rng, 40000);
      sender.enqueue(id, PayloadFormat::kDraco, sent[id]);
    }
    for (int step = 0; step < 2000000 && !sender.idle(); ++step) {
      sender.poll(link.device());
      REQUIRE(receiver.poll(link.host()).ok());
      link.step();
    }
    REQUIRE(sender.idle());
  }
  const FaultCounts& f = link.faults();
  MESSAGE("faults: ", f.total(), " (dropped ", f.dropped, ", duplicated ", f.duplicated, ", reordered ", f.reordered, ", bit flips ",
          f.bit_flipped, ", truncated ", f.truncated, ", stalls ", f.stalled, ", disconnects ", f.disconnects, ") over ",
          link.packets_sent(), " packets, ", sent.size(), " scans");
  CHECK(f.total() >= 10000);
  CHECK(corrupted == 0);
  auto contents = read_journal(path);
  REQUIRE(contents.ok());
  std::map<std::uint64_t, int> journaled;
  for (const JournalRecord& r : contents->records) {
    ++journaled[r.scan_id];
    CHECK(r.payload == sent.at(r.scan_id));
  }
  int stored = 0, failed = 0;
  for (const auto& [scan, bytes] : sent) {
    const ScanOutcome o = sender.outcome(scan);
    CHECK(o != ScanOutcome::kPending);
    if (o == ScanOutcome::kStored) {
      ++stored;
      CHECK(journaled[scan] == 1);  // acknowledged ⇒ in the journal, once
    } else {
      ++failed;
      CHECK_FALSE(sender.failure(scan).empty());
    }
    CHECK(deliveries[scan] <= 1);
  }
  MESSAGE(stored, " scans stored, ", failed, " reported failed");
  CHECK(stored > static_cast<int>(sent.size()) * 9 / 10);
  fs::remove(path);
}

TEST_CASE("session: a receiver restarted mid-transfer recovers its journal and the sender resumes") {
  const fs::path path = temp_journal("restart");
  std::map<std::uint64_t, std::vector<std::uint8_t>> sent;
  ScanSender sender({.chunk_bytes = 4096, .timeout_steps = 4, .max_attempts = 1000});
  Rng rng(3);
  for (std::uint64_t id = 1; id <= 20; ++id) {
    sent[id] = random_payload(rng, 30000);
    sender.enqueue(id, PayloadFormat::kPly, sent[id]);
  }
  LoopbackLink link;
  for (int restart = 0; restart < 8 && !sender.idle(); ++restart) {
    auto journal = Journal::open(path);  // "after a crash": the previous receiver is gone
    REQUIRE(journal.ok());
    ScanReceiver receiver(*journal, {});
    const int steps = 50 + static_cast<int>(rng.below(400));
    for (int step = 0; step < steps && !sender.idle(); ++step) {
      sender.poll(link.device());
      REQUIRE(receiver.poll(link.host()).ok());
      link.step();
    }
  }
  {
    auto journal = Journal::open(path);
    REQUIRE(journal.ok());
    ScanReceiver receiver(*journal, {});
    for (int step = 0; step < 200000 && !sender.idle(); ++step) {
      sender.poll(link.device());
      REQUIRE(receiver.poll(link.host()).ok());
      link.step();
    }
  }
  REQUIRE(sender.idle());
  auto contents = read_journal(path);
  REQUIRE(contents.ok());
  CHECK(contents->records.size() == sent.size());
  for (const JournalRecord& r : contents->records) CHECK(r.payload == sent.at(r.scan_id));
  for (const auto& [id, bytes] : sent) CHECK(sender.outcome(id) == ScanOutcome::kStored);
  fs::remove(path);
}

TEST_CASE("journal: a torn last record is detected, reported and cut off, a damaged middle record skipped") {
  const fs::path path = temp_journal("torn");
  Rng rng(4);
  std::vector<std::vector<std::uint8_t>> payloads;
  {
    auto j = Journal::open(path);
    REQUIRE(j.ok());
    for (std::uint64_t id = 1; id <= 5; ++id) {
      payloads.push_back(random_payload(rng, 5000));
      REQUIRE(j->append(id, PayloadFormat::kGlb, payloads.back()).ok());
    }
  }
  const auto full = fs::file_size(path);
  auto all = read_journal(path);
  REQUIRE(all.ok());
  REQUIRE(all->records.size() == 5);
  const std::uint64_t last_start = all->records.back().file_offset;
  // Cut inside the last record at many points: four records survive, the tear is reported.
  for (std::uint64_t cut = last_start + 1; cut < full; cut += std::max<std::uint64_t>(1, (full - last_start) / 17)) {
    fs::resize_file(path, cut);
    auto j = Journal::open(path);
    REQUIRE(j.ok());
    CHECK(j->recovered().records.size() == 4);
    CHECK(j->recovered().torn_tail);
    REQUIRE(j->recovered().problems.size() == 1);
    CHECK(j->recovered().problems[0].find("torn record at offset " + std::to_string(last_start)) != std::string::npos);
    CHECK(fs::file_size(path) == last_start);  // cut off on open
    REQUIRE(j->append(5, PayloadFormat::kGlb, payloads[4]).ok());  // and the next append is clean
  }
  auto again = read_journal(path);
  REQUIRE(again.ok());
  CHECK(again->records.size() == 5);
  CHECK_FALSE(again->torn_tail);
  // A flipped byte inside record 2: it is skipped, the others are kept.
  {
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(again->records[1].file_offset + 100));
    f.put('\x7f');
  }
  auto damaged = read_journal(path);
  REQUIRE(damaged.ok());
  CHECK(damaged->records.size() == 4);
  CHECK_FALSE(damaged->torn_tail);
  CHECK(damaged->skipped_bytes > 0);
  CHECK(damaged->records[1].scan_id == 3);
  CHECK(read_journal("/nonexistent/x.journal").status().code() == ErrorCode::kIoError);
  // A declared size over the limit is refused without allocating.
  auto record = encode_journal_record(9, PayloadFormat::kGlb, std::vector<std::uint8_t>(10, 1));
  for (int k = 0; k < 8; ++k) record[20 + static_cast<std::size_t>(k)] = 0xFF;
  std::vector<std::uint8_t> huge_file = encode_journal_header(new_file_header(kJournalFormat, "test"));
  huge_file.insert(huge_file.end(), record.begin(), record.end());
  const auto huge = parse_journal(huge_file);
  REQUIRE(huge.ok());
  CHECK(huge->records.empty());
  CHECK(huge->torn_tail);
  CHECK(huge->problems.at(0).find("declared size over the limit") != std::string::npos);
  fs::remove(path);
}

TEST_CASE("session loop: processing overlaps reception, a full queue pushes back, every scan gets its result") {
  const fs::path path = temp_journal("loop");
  auto journal = Journal::open(path);
  REQUIRE(journal.ok());
  LoopbackLink link;
  SenderOptions so;
  so.chunk_bytes = 2048;
  ScanSender sender(so);
  Rng rng(11);
  std::map<std::uint64_t, std::vector<std::uint8_t>> sent;
  for (std::uint64_t id = 1; id <= 8; ++id) {
    sent[id] = random_payload(rng, 20000);
    sender.enqueue(id, PayloadFormat::kGlb, sent[id]);
  }
  std::atomic<int> in_process{0};
  std::atomic<int> max_in_process{0};
  auto process = [&](const JournalRecord& scan) {
    max_in_process = std::max(max_in_process.load(), ++in_process);
    std::this_thread::sleep_for(std::chrono::milliseconds(15));  // the Processor's work
    if (scan.scan_id == 5) {
      --in_process;
      throw std::runtime_error("scan 5 \"fails\"");
    }
    std::string json = "{\"scan_id\":" + std::to_string(scan.scan_id) + ",\"bytes\":" + std::to_string(scan.payload.size()) + "}";
    --in_process;
    return json;
  };
  std::vector<std::uint64_t> callback_order;
  SessionLoopOptions lo;
  lo.queue_capacity = 1;
  lo.workers = 2;
  SessionLoop loop(*journal, link.host(), process, [&](std::uint64_t id, const std::string&) { callback_order.push_back(id); }, lo);
  std::uint64_t most_ahead = 0;  // scans stored but not yet processed, at most
  // Steps paced in time (the workers sleep in real time), up to 20 s.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (std::chrono::steady_clock::now() < deadline && (!sender.idle() || loop.processed() < 8 || sender.results().size() < 8)) {
    sender.poll(link.device());
    REQUIRE(loop.poll().ok());
    link.step();
    most_ahead = std::max<std::uint64_t>(most_ahead, loop.stored() - std::min(loop.stored(), loop.processed()));
    std::this_thread::sleep_for(std::chrono::microseconds(50));
  }
  REQUIRE(loop.finish(2000));
  for (std::uint64_t id = 1; id <= 8; ++id) CHECK(sender.outcome(id) == ScanOutcome::kStored);
  CHECK(loop.stored() == 8);
  CHECK(loop.processed() == 8);
  CHECK(most_ahead >= 2);           // reception ran ahead of processing: they overlapped
  CHECK(max_in_process.load() == 2);  // both workers were busy at once
  CHECK(loop.peak_queue() <= 1);    // the bound held
  CHECK(loop.refused_busy() > 0);   // and the sender was pushed back
  CHECK(callback_order.size() == 8);
  REQUIRE(sender.results().size() == 8);
  CHECK(sender.results().at(3) == "{\"scan_id\":3,\"bytes\":" + std::to_string(sent[3].size()) + "}");
  CHECK(sender.results().at(5).find("\"error\":\"processing threw: scan 5 \\\"fails\\\"\"") != std::string::npos);
  auto records = read_journal(path);
  REQUIRE(records.ok());
  REQUIRE(records->records.size() == 8);
  for (const auto& r : records->records) CHECK(r.payload == sent[r.scan_id]);
  fs::remove(path);
}

TEST_CASE("wire recording: a captured faulty session plays back to the same journal, torn and damaged files keep their intact prefix") {
  const fs::path live_path = temp_journal("wire_live"), replay_path = temp_journal("wire_replay");
  const fs::path capture = fs::temp_directory_path() / ("turnstyle_wire_" + std::to_string(::getpid()) + ".tswr");
  FaultPlan plan;
  plan.drop = plan.duplicate = plan.bit_flip = plan.truncate = 0.03;
  plan.seed = 5;
  const CapturedSession captured = capture_session(capture, live_path, plan, 5, 1500, 9000, 3);
  const auto& sent = captured.sent;
  CHECK(captured.packets > 20);
  CHECK(captured.faults > 0);
  auto wire = read_wire_recording(capture);
  REQUIRE(wire.ok());
  CHECK_FALSE(wire->damaged_tail);
  {
    auto journal = Journal::open(replay_path);
    REQUIRE(journal.ok());
    PlaybackLink playback(*wire);
    ScanReceiver host(*journal, {});
    while (!playback.finished()) REQUIRE(host.poll(playback).ok());
    CHECK(playback.host_packets() > 0);
  }
  auto live = read_journal(live_path), replayed = read_journal(replay_path);
  REQUIRE(live.ok());
  REQUIRE(replayed.ok());
  REQUIRE(live->records.size() == replayed->records.size());
  for (std::size_t i = 0; i < live->records.size(); ++i) {
    CHECK(live->records[i].scan_id == replayed->records[i].scan_id);
    CHECK(live->records[i].payload == replayed->records[i].payload);
    CHECK(live->records[i].payload == sent.at(live->records[i].scan_id));
  }
  // Torn at every length: never an error beyond the header, never more packets than intact.
  std::ifstream in(capture, std::ios::binary);
  const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::size_t previous = 0;
  CHECK(wire->header.format == kWireRecordingFormat);
  CHECK(wire->header.creator.find("turnstyle") == 0);
  for (std::size_t n = wire->header_bytes; n <= std::min<std::size_t>(bytes.size(), 3000); ++n) {
    auto torn = parse_wire_recording(std::span(bytes).first(n));
    REQUIRE(torn.ok());
    CHECK(torn->packets.size() >= previous);
    CHECK(torn->damaged_tail == !torn->problem.empty());
    if (torn->damaged_tail) CHECK(torn->packets.size() < wire->packets.size());
    previous = torn->packets.size();
  }
  for (std::size_t n = 0; n < wire->header_bytes; ++n) CHECK_FALSE(parse_wire_recording(std::span(bytes).first(n)).ok());
  // A flipped byte in the middle: the packets before it survive, the damage is named.
  std::vector<std::uint8_t> flipped = bytes;
  flipped[bytes.size() / 2] ^= 0x40;
  auto damaged = parse_wire_recording(flipped);
  REQUIRE(damaged.ok());
  CHECK(damaged->damaged_tail);
  CHECK(damaged->packets.size() < wire->packets.size());
  CHECK(damaged->packets.size() > 0);
  // A declared length of 4 GiB is refused before anything is allocated.
  std::vector<std::uint8_t> huge(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(wire->header_bytes));
  for (std::uint8_t b : {1, 0, 0, 0, 0, 0, 0, 0, 0, 0xff, 0xff, 0xff, 0xff}) huge.push_back(b);
  auto refused = parse_wire_recording(huge);
  REQUIRE(refused.ok());
  CHECK(refused->problem.find("over the maximum") != std::string::npos);
  std::vector<std::uint8_t> wrong = bytes;
  wrong[4] = 9;  // version 9
  LoopbackLink errors_link;
  Link& link_for_errors = errors_link.host();
  CHECK(parse_wire_recording(wrong).status().code() == ErrorCode::kUnsupported);
  CHECK_FALSE(read_wire_recording("/nonexistent/capture.tswr").ok());
  CHECK_FALSE(RecordingLink::open(link_for_errors, "/nonexistent/dir/capture.tswr").ok());
  fs::remove(capture);
  fs::remove(live_path);
  fs::remove(replay_path);
}

TEST_CASE("session loop: a wire playback waits for queue room — the recorded scanner cannot resend a scan refused busy") {
  // A clean live session captured; nothing was refused in it.
  const fs::path capture = fs::temp_directory_path() / ("turnstyle_wire_room_" + std::to_string(::getpid()) + ".tswr");
  const fs::path live_path = temp_journal("room_live");
  const auto sent = capture_session(capture, live_path, FaultPlan{}, 4, 4096, 6000, 8).sent;
  fs::remove(live_path);
  auto wire = read_wire_recording(capture);
  REQUIRE(wire.ok());
  // Played back into a loop whose one worker is slow and whose queue holds one scan: the
  // playback delivers all four scans within one poll, far faster than they are processed.
  auto play = [&](bool wait_for_room) {
    const fs::path path = temp_journal(wait_for_room ? "room_wait" : "room_refuse");
    auto journal = Journal::open(path);
    REQUIRE(journal.ok());
    PlaybackLink playback(*wire);
    // Waiting: each scan takes 200 ms. Refusing: the worker holds its first scan until the
    // playback is over, so the queue is full for certain when the later scans arrive.
    std::atomic<bool> released{false};
    auto process = [&](const JournalRecord& scan) {
      if (wait_for_room) {
        std::this_thread::sleep_for(std::chrono::milliseconds(200));
      } else {
        while (!released) std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
      return "{\"scan_id\":" + std::to_string(scan.scan_id) + "}";
    };
    std::vector<std::uint64_t> results;
    SessionLoopOptions lo;
    lo.queue_capacity = 1;
    lo.workers = 1;
    lo.wait_for_room = wait_for_room;
    SessionLoop loop(*journal, playback, process, [&](std::uint64_t id, const std::string&) { results.push_back(id); }, lo);
    while (!playback.finished()) REQUIRE(loop.poll().ok());
    released = true;
    REQUIRE(loop.finish(10'000));
    std::sort(results.begin(), results.end());
    if (wait_for_room) {
      CHECK(loop.refused_busy() == 0);
      CHECK(loop.stored() == 4);
      CHECK(results == std::vector<std::uint64_t>{1, 2, 3, 4});
      auto records = read_journal(path);
      REQUIRE(records.ok());
      REQUIRE(records->records.size() == 4);
      for (const auto& r : records->records) CHECK(r.payload == sent.at(r.scan_id));
    } else {
      // What serve --playback did before: the scans refused busy are lost for good.
      CHECK(loop.refused_busy() > 0);
      CHECK(loop.stored() <= 2);  // one held by the worker, one queued
      CHECK(results.size() == loop.stored());
    }
    fs::remove(path);
  };
  play(true);
  play(false);
  fs::remove(capture);
}

// glibc's own allocator only: the sanitizers replace it (and ignore mallopt). g++ says so by
// __SANITIZE_ADDRESS__, clang by __has_feature.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define TS_TEST_REPLACED_ALLOCATOR 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || __has_feature(memory_sanitizer)
#define TS_TEST_REPLACED_ALLOCATOR 1
#endif
#endif
#if defined(__GLIBC__) && (__GLIBC__ > 2 || __GLIBC_MINOR__ >= 33) && !defined(TS_TEST_REPLACED_ALLOCATOR)
TEST_CASE("keep_freed_memory: a scan-sized block comes from the heap, not a mapping of its own") {
  // glibc's default maps a block this large on its own (from 128 KiB, rising only after such
  // blocks are freed), so it would be unmapped, and faulted in again, scan after scan.
  CHECK_FALSE(keep_freed_memory({.separate_block_bytes = std::size_t{1} << 40, .kept_free_bytes = 1}));
  REQUIRE(keep_freed_memory());
  const std::size_t mapped = ::mallinfo2().hblkhd;
  constexpr std::size_t kBlock = std::size_t{8} << 20;
  auto* block = static_cast<char*>(std::malloc(kBlock));
  REQUIRE(block != nullptr);
  block[0] = block[kBlock - 1] = 1;
  CHECK(::mallinfo2().hblkhd < mapped + kBlock);
  std::free(block);
  // Beyond the threshold a block is still a mapping of its own, returned when freed.
  auto* huge = static_cast<char*>(std::malloc(std::size_t{48} << 20));
  REQUIRE(huge != nullptr);
  CHECK(::mallinfo2().hblkhd >= mapped + (std::size_t{48} << 20));
  std::free(huge);
}
#endif
