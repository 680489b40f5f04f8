// The files a session writes are safe to point at anything: a file that is not a journal or a
// capture is refused and left byte-identical; a journal has one writer at a time, and the
// refused second one is told who holds it; a format-1 journal is still read but not appended
// to; an append the disk cannot take leaves the journal as it was, and its scan is refused
// (NACK storage, ERROR frame), not acknowledged.
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <optional>

#include <doctest/doctest.h>

#include "support/temp_path.h"

#include "turnstyle/base/random.h"
#include "turnstyle/bridge/journal.h"
#include "turnstyle/bridge/link.h"
#include "turnstyle/bridge/session.h"
#include "turnstyle/bridge/session_file.h"
#include "turnstyle/bridge/wire_recording.h"

using namespace turnstyle;
using namespace turnstyle::bridge;
namespace fs = std::filesystem;

namespace {

fs::path temp_file(const std::string& name) { return test::temp_path("file_" + name, ""); }

std::vector<std::uint8_t> file_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_bytes(const fs::path& p, const std::vector<std::uint8_t>& b) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

/// Runs `body` in a forked child whose file-size limit is `max_file_bytes` (writes past it fail
/// with EFBIG, as a full disk fails them with ENOSPC; SIGXFSZ ignored); the child's exit code
/// (`body`'s return value: 0 when all its checks held, else the number of the one that failed).
template <typename Body>
int in_child_with_file_limit(std::uint64_t max_file_bytes, Body body) {
  const pid_t child = ::fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    ::signal(SIGXFSZ, SIG_IGN);
    struct rlimit limit {};
    limit.rlim_cur = limit.rlim_max = max_file_bytes;
    _exit(::setrlimit(RLIMIT_FSIZE, &limit) != 0 ? 100 : body());
  }
  int status = 0;
  ::waitpid(child, &status, 0);
  REQUIRE(WIFEXITED(status));
  return WEXITSTATUS(status);
}

std::vector<std::uint8_t> random_bytes(Rng& rng, std::size_t n) {
  std::vector<std::uint8_t> b(n);
  for (auto& x : b) x = static_cast<std::uint8_t>(rng.below(256));
  return b;
}

}  // namespace

TEST_CASE("session file: the header round-trips, and every cut or flipped byte of it is refused") {
  FileHeader h = new_file_header(7, "turnstyle test");
  CHECK(h.created_unix_us > 1'700'000'000'000'000ull);  // after 2023
  const auto bytes = encode_file_header("TSJF", h);
  std::size_t size = 0;
  auto back = parse_file_header(bytes, "TSJF", size);
  REQUIRE(back.ok());
  CHECK(size == bytes.size());
  CHECK(back->format == 7);
  CHECK(back->created_unix_us == h.created_unix_us);
  CHECK(back->creator == "turnstyle test");
  CHECK_FALSE(parse_file_header(bytes, "TSWR", size).ok());
  for (std::size_t n = 0; n < bytes.size(); ++n) CHECK_FALSE(parse_file_header(std::span(bytes).first(n), "TSJF", size).ok());
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    auto flipped = bytes;
    flipped[i] ^= 0x10;
    CHECK_FALSE(parse_file_header(flipped, "TSJF", size).ok());
  }
  CHECK(new_file_header(1, std::string(1000, 'x')).creator.size() == kMaxCreatorBytes);
  CHECK(new_file_header(1, "").creator.find("turnstyle ") == 0);
}

TEST_CASE("journal: a file that is not a journal is refused by open and read, and left byte-identical") {
  Rng rng(11);
  const fs::path path = temp_file("foreign");
  // A glTF-like text, random bytes, one byte, a damaged journal header, and a journal whose
  // header was cut: each is refused, not truncated and not appended to.
  std::vector<std::vector<std::uint8_t>> foreign = {
      {'{', '"', 'a', 's', 's', 'e', 't', '"', ':', '{', '}', '}'}, random_bytes(rng, 400000), {'T'}};
  auto header = encode_journal_header(new_file_header(kJournalFormat, "test"));
  auto flipped = header;
  flipped[10] ^= 1;
  foreign.push_back(flipped);
  foreign.emplace_back(header.begin(), header.end() - 3);
  auto future = encode_journal_header(new_file_header(9, "a later turnstyle"));
  foreign.push_back(future);
  for (const auto& bytes : foreign) {
    write_bytes(path, bytes);
    auto j = Journal::open(path);
    REQUIRE_FALSE(j.ok());
    CHECK(j.status().message().find("left as it is") != std::string::npos);
    CHECK(file_bytes(path) == bytes);
    auto r = read_journal(path);
    REQUIRE_FALSE(r.ok());
    CHECK(r.status().message().find(path.string()) != std::string::npos);
  }
  CHECK(Journal::open(path).status().code() == ErrorCode::kUnsupported);  // the format-9 one
  CHECK(parse_journal({}).status().message().find("empty") != std::string::npos);
  // A directory is not a journal either.
  CHECK_FALSE(Journal::open(fs::temp_directory_path()).ok());
  fs::remove(path);
}

TEST_CASE("journal: a new or empty file gets the header, a format-1 journal is read but not appended to") {
  const fs::path path = temp_file("header");
  const std::vector<std::uint8_t> payload = {1, 2, 3, 4, 5};
  {
    auto j = Journal::open(path, {}, "turnstyle test-suite");
    REQUIRE(j.ok());
    CHECK(j->recovered().records.empty());
    CHECK(j->recovered().header.format == kJournalFormat);
    REQUIRE(j->append(4, PayloadFormat::kPly, payload).ok());
  }
  auto read = read_journal(path);
  REQUIRE(read.ok());
  CHECK(read->header.format == kJournalFormat);
  CHECK(read->header.creator == "turnstyle test-suite");
  REQUIRE(read->records.size() == 1);
  CHECK(read->records[0].payload == payload);
  // An existing empty file (touch) is a new journal.
  write_bytes(path, {});
  {
    auto j = Journal::open(path);
    REQUIRE(j.ok());
    REQUIRE(j->append(1, PayloadFormat::kPly, payload).ok());
  }
  CHECK(read_journal(path)->records.size() == 1);
  // Format 1: the records with no file header. Read; refused for appending, untouched.
  std::vector<std::uint8_t> legacy = encode_journal_record(1, PayloadFormat::kGlb, payload);
  const auto second = encode_journal_record(2, PayloadFormat::kGlb, payload);
  legacy.insert(legacy.end(), second.begin(), second.end());
  write_bytes(path, legacy);
  auto old = read_journal(path);
  REQUIRE(old.ok());
  CHECK(old->header.format == 1);
  CHECK(old->records.size() == 2);
  auto refused = Journal::open(path);
  REQUIRE_FALSE(refused.ok());
  CHECK(refused.status().message().find("format-1") != std::string::npos);
  CHECK(file_bytes(path) == legacy);
  fs::remove(path);
}

TEST_CASE("journal: one writer at a time — a second open is refused, in this process and in another one that is named") {
  const fs::path path = temp_file("lock");
  std::optional<Result<Journal>> first(Journal::open(path));
  REQUIRE(first->ok());
  Journal& journal = **first;
  REQUIRE(journal.append(1, PayloadFormat::kGlb, std::vector<std::uint8_t>{9, 9}).ok());
  const auto before = file_bytes(path);
  auto second = Journal::open(path);
  REQUIRE_FALSE(second.ok());
  CHECK(second.status().message().find("open for writing by another session (this process)") != std::string::npos);
  // Reading while a session writes is allowed.
  CHECK(read_journal(path).ok());
  // Another process is refused and told which process holds the journal.
  const pid_t child = ::fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    auto other = Journal::open(path);
    const bool named = !other.ok() && other.status().message().find("process " + std::to_string(::getppid())) != std::string::npos;
    _exit(other.ok() ? 1 : named ? 0 : 2);
  }
  int status = 0;
  ::waitpid(child, &status, 0);
  REQUIRE(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 0);
  CHECK(file_bytes(path) == before);
  // Released with the journal.
  first.reset();
  CHECK(Journal::open(path).ok());
  fs::remove(path);
}

TEST_CASE("journal: an append the disk cannot take fails and leaves the journal as it was, the next one that fits is stored") {
  const fs::path path = temp_file("full");
  {
    auto j = Journal::open(path);
    REQUIRE(j.ok());
    REQUIRE(j->append(1, PayloadFormat::kGlb, std::vector<std::uint8_t>(1000, 1)).ok());
  }
  const auto before = file_bytes(path);
  // A child whose file-size limit stops writes 20 000 bytes past the journal's end: a 100 000-byte
  // scan fails part-way and is cut off.
  const int failed_check = in_child_with_file_limit(before.size() + 20000, [&] {
    auto j = Journal::open(path);
    if (!j.ok()) return 11;
    Status big = j->append(2, PayloadFormat::kGlb, std::vector<std::uint8_t>(100000, 2));
    if (big.ok() || big.code() != ErrorCode::kIoError) return 12;
    if (j->contains(2)) return 13;
    if (!j->append(3, PayloadFormat::kGlb, std::vector<std::uint8_t>(5000, 3)).ok()) return 14;
    return 0;
  });
  CHECK(failed_check == 0);
  auto after = read_journal(path);
  REQUIRE(after.ok());
  CHECK(after->problems.empty());
  REQUIRE(after->records.size() == 2);
  CHECK(after->records[0].scan_id == 1);
  CHECK(after->records[1].scan_id == 3);
  CHECK(std::equal(before.begin(), before.end(), file_bytes(path).begin()));
  fs::remove(path);
}

TEST_CASE("wire recording: a capture never writes over an existing file, foreign or its own") {
  const fs::path path = temp_file("capture");
  LoopbackLink link;
  Rng rng(12);
  const auto foreign = random_bytes(rng, 5000);
  write_bytes(path, foreign);
  auto refused = RecordingLink::open(link.host(), path);
  REQUIRE_FALSE(refused.ok());
  CHECK(refused.status().message().find("already exists (5000 bytes)") != std::string::npos);
  CHECK(file_bytes(path) == foreign);
  CHECK(read_wire_recording(path).status().message().find("not a wire recording") != std::string::npos);
  fs::remove(path);
  {
    auto capture = RecordingLink::open(link.host(), path, "turnstyle test");
    REQUIRE(capture.ok());
    REQUIRE(capture->send(std::vector<std::uint8_t>{1, 2, 3}).ok());
    // Its own file is locked while it writes.
    CHECK_FALSE(RecordingLink::open(link.host(), path).ok());
  }
  const auto own = file_bytes(path);
  CHECK_FALSE(RecordingLink::open(link.host(), path).ok());
  CHECK(file_bytes(path) == own);
  auto read = read_wire_recording(path);
  REQUIRE(read.ok());
  CHECK(read->header.creator == "turnstyle test");
  REQUIRE(read->packets.size() == 1);
  CHECK(read->packets[0].direction == WireDirection::kHostToDevice);
  // Format 1 (the magic and the format alone) is still read.
  std::vector<std::uint8_t> v1 = {'T', 'S', 'W', 'R', 1, 0, 0, 0};
  auto old = parse_wire_recording(v1);
  REQUIRE(old.ok());
  CHECK(old->header.format == 1);
  CHECK(old->packets.empty());
  fs::remove(path);
}

TEST_CASE("session: a scan the journal cannot store is NACKed, the scanner is told why and keeps it, the stored one stays stored") {
  const fs::path path = temp_file("storage");
  const std::vector<std::uint8_t> small(3000, 7), large(200000, 8);
  // In a child whose file-size limit the large scan runs into.
  const int failed_check = in_child_with_file_limit(50000, [&] {
    auto journal = Journal::open(path);
    if (!journal.ok()) return 11;
    LoopbackLink link;
    ScanSender sender({.chunk_bytes = 8192, .timeout_steps = 3, .max_attempts = 5});
    sender.enqueue(1, PayloadFormat::kGlb, small);
    sender.enqueue(2, PayloadFormat::kGlb, large);
    sender.enqueue(3, PayloadFormat::kGlb, small);
    ScanReceiver receiver(*journal, {});
    for (int step = 0; step < 100000 && !sender.idle(); ++step) {
      sender.poll(link.device());
      if (!receiver.poll(link.host()).ok()) return 12;  // a journal failure is not a receiver error
      link.step();
    }
    if (!sender.idle()) return 13;
    if (sender.outcome(1) != ScanOutcome::kStored || sender.outcome(3) != ScanOutcome::kStored) return 14;
    if (sender.outcome(2) != ScanOutcome::kFailed) return 15;
    if (sender.failure(2).find("could not store it") == std::string::npos) return 16;
    if (sender.host_error().find("File too large") == std::string::npos) return 17;  // the ERROR frame
    if (receiver.storage_error().ok() || receiver.refused_storage() < 1 || receiver.stored() != 2) return 18;
    return 0;
  });
  CHECK(failed_check == 0);
  auto contents = read_journal(path);
  REQUIRE(contents.ok());
  CHECK(contents->problems.empty());
  REQUIRE(contents->records.size() == 2);
  CHECK(contents->records[0].scan_id == 1);
  CHECK(contents->records[1].scan_id == 3);
  CHECK(contents->records[1].payload == small);
  fs::remove(path);
}

TEST_CASE("journal: cut at every length, a prefix shorter than the header is refused, a longer one keeps its whole records") {
  const fs::path path = temp_file("every_cut");
  Rng rng(13);
  std::vector<std::uint64_t> ends;  // file size after each record
  {
    auto j = Journal::open(path);
    REQUIRE(j.ok());
    ends.push_back(j->recovered().valid_bytes);
    for (std::uint64_t id = 1; id <= 4; ++id) {
      REQUIRE(j->append(id, PayloadFormat::kDraco, random_bytes(rng, 40 + rng.below(200))).ok());
      ends.push_back(fs::file_size(path));
    }
  }
  const auto bytes = file_bytes(path);
  const std::size_t header = ends.front();
  for (std::size_t n = 0; n <= bytes.size(); ++n) {
    CAPTURE(n);
    auto c = parse_journal(std::span(bytes).first(n));
    if (n < header) {
      REQUIRE_FALSE(c.ok());
      CHECK_FALSE(c.status().message().empty());
      continue;
    }
    REQUIRE(c.ok());
    const auto whole = static_cast<std::size_t>(std::upper_bound(ends.begin(), ends.end(), n) - ends.begin()) - 1;
    CHECK(c->records.size() == whole);
    CHECK(c->valid_bytes == ends[whole]);
    CHECK(c->torn_tail == (n != ends[whole]));
  }
  fs::remove(path);
}

TEST_CASE("session: a scan id the journal holds with another payload is refused, not acknowledged as the stored scan") {
  const fs::path path = temp_file("id_in_use");
  const std::vector<std::uint8_t> first(5000, 1), second(6000, 2);
  {
    auto journal = Journal::open(path);
    REQUIRE(journal.ok());
    REQUIRE(journal->append(7, PayloadFormat::kGlb, first).ok());
  }
  auto journal = Journal::open(path);
  REQUIRE(journal.ok());
  ScanReceiver receiver(*journal, {});
  LoopbackLink link;
  // A scanner whose counter restarted sends a new scan under id 7, then the old scan again.
  ScanSender sender({.chunk_bytes = 4096, .timeout_steps = 3, .max_attempts = 20});
  sender.enqueue(7, PayloadFormat::kGlb, second);
  sender.enqueue(8, PayloadFormat::kGlb, second);
  ScanSender resend({.chunk_bytes = 4096, .timeout_steps = 3, .max_attempts = 20});
  resend.enqueue(7, PayloadFormat::kGlb, first);
  for (int step = 0; step < 2000 && !(sender.idle() && resend.idle()); ++step) {
    sender.idle() ? resend.poll(link.device()) : sender.poll(link.device());
    REQUIRE(receiver.poll(link.host()).ok());
    link.step();
  }
  REQUIRE(sender.idle());
  REQUIRE(resend.idle());
  CHECK(sender.outcome(7) == ScanOutcome::kFailed);
  CHECK(sender.failure(7).find("already stored another scan under id 7") != std::string::npos);
  CHECK(sender.host_error().find("send it under a new id") != std::string::npos);
  CHECK(sender.outcome(8) == ScanOutcome::kStored);
  CHECK(resend.outcome(7) == ScanOutcome::kStored);  // the same payload again: a resend, already stored
  CHECK(receiver.refused_id_in_use() == 1);
  auto contents = read_journal(path);
  REQUIRE(contents.ok());
  REQUIRE(contents->records.size() == 2);
  CHECK(contents->records[0].payload == first);
  CHECK(contents->records[1].scan_id == 8);
  fs::remove(path);
}
