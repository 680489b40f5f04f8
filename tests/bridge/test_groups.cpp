// Groups in the session (protocol version 2, journal format 3): every group decided once with
// exactly its stored scans over a faulty link; HELLO negotiation with a version-1 peer on
// either side; the host's own groups; a failed scan; a host restarted within a group; group
// records in the journal and what damage and older formats do to them.
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <stdexcept>

#include <doctest/doctest.h>

#include "support/synthetic_library.h"
#include "support/temp_path.h"

#include "turnstyle/base/random.h"
#include "turnstyle/bridge/group_decision.h"
#include "turnstyle/bridge/journal.h"
#include "turnstyle/bridge/link.h"
#include "turnstyle/bridge/session.h"
#include "turnstyle/bridge/session_loop.h"
#include "turnstyle/store/library_index.h"
#include "turnstyle/store/library_neighbourhood.h"

using namespace turnstyle;
using namespace turnstyle::bridge;
namespace fs = std::filesystem;

namespace {

fs::path temp_journal(const std::string& name) { return test::temp_path("groups_" + name); }

std::vector<std::uint8_t> payload_for(std::uint64_t id, std::size_t bytes) {
  std::vector<std::uint8_t> b(bytes);
  for (std::size_t i = 0; i < bytes; ++i) b[i] = static_cast<std::uint8_t>(id * 31 + i);
  return b;
}

/// Stands in for the Processor: every scan is "classified" (a one-entry D_f row holding its
/// id), except the ids in `failing`, which throw.
ScanProcessor fake_processor(std::set<std::uint64_t> failing = {}) {
  return [failing](const JournalRecord& scan) {
    if (failing.count(scan.scan_id)) throw std::runtime_error("cannot decode scan " + std::to_string(scan.scan_id));
    ProcessedScan out("{\"scan_id\":" + std::to_string(scan.scan_id) + "}");
    GroupMember m;
    m.classification.distances = Eigen::VectorXd::Constant(1, static_cast<double>(scan.scan_id));
    out.member = std::move(m);
    return out;
  };
}

/// What the decider saw of each group, by group id, and how often each was decided.
struct Decided {
  std::map<std::uint64_t, SessionGroup> groups;
  std::map<std::uint64_t, int> times;
};

SessionLoopOptions deciding(Decided& d, unsigned workers = 2) {
  SessionLoopOptions o;
  o.workers = workers;
  o.decide = [&d](const SessionGroup& g) {
    ++d.times[g.end.group];
    d.groups[g.end.group] = g;
    return std::vector<std::string>{"group " + std::to_string(g.end.group)};
  };
  return o;
}

/// Steps a sender and a session loop over `link` until the sender is idle and the loop done.
void run(ScanSender& sender, SessionLoop& loop, LoopbackLink& link, int max_steps = 4000000) {
  for (int step = 0; step < max_steps && !sender.idle(); ++step) {
    sender.poll(link.device());
    REQUIRE(loop.poll().ok());
    link.step();
  }
  REQUIRE(sender.idle());
  REQUIRE(loop.finish(10000));
}

}  // namespace

TEST_CASE("groups: over a faulty link each group is decided once with exactly its stored scans — lost, duplicated, reordered GROUP_ENDs change nothing") {
  const fs::path path = temp_journal("faults");
  auto journal = Journal::open(path);
  REQUIRE(journal.ok());
  LoopbackLink link({.drop = 0.1, .duplicate = 0.1, .reorder = 0.05, .bit_flip = 0.05, .truncate = 0.02, .stall = 0.05,
                     .disconnect = 0.003, .stall_steps = 9, .disconnect_steps = 15, .seed = 21});
  ScanSender sender({.chunk_bytes = 1024, .timeout_steps = 6, .max_attempts = 40});
  constexpr int kGroups = 12, kPerGroup = 4;
  std::uint64_t id = 0;
  for (std::uint64_t g = 1; g <= kGroups; ++g) {
    for (int k = 0; k < kPerGroup; ++k) {
      ++id;
      sender.enqueue(id, PayloadFormat::kGlb, payload_for(id, 3000), g);
    }
    ++id;
    sender.enqueue(id, PayloadFormat::kGlb, payload_for(id, 500));  // between groups, in none
    sender.end_group(g, "set " + std::to_string(g));
  }
  Decided decided;
  SessionLoop loop(*journal, link.host(), fake_processor(), {}, deciding(decided));
  run(sender, loop, link);
  MESSAGE("faults injected: ", link.faults().total());
  CHECK(link.faults().total() > 200);
  CHECK(sender.version() == 2);
  auto contents = read_journal(path);
  REQUIRE(contents.ok());
  std::map<std::uint64_t, int> ends_stored;
  for (const JournalGroupEnd& e : contents->group_ends) ++ends_stored[e.group];
  // Replay's view of the same journal.
  const auto replayed = journal_groups(*contents, std::vector<std::optional<GroupMember>>(contents->records.size(), GroupMember{}), {});
  int ended = 0;
  for (std::uint64_t g = 1; g <= kGroups; ++g) {
    if (sender.group_outcome(g) != ScanOutcome::kStored) {
      CHECK(decided.times[g] == 0);
      continue;
    }
    ++ended;
    CHECK(ends_stored[g] == 1);   // one end record, however many GROUP_ENDs arrived
    CHECK(decided.times[g] == 1);  // decided once
    const SessionGroup& got = decided.groups[g];
    CHECK(got.end.declared_scans == kPerGroup);
    CHECK(got.end.name == "set " + std::to_string(g));
    // Exactly the group's scans that its sender saw stored, in scan order.
    std::vector<std::uint64_t> expected;
    for (std::uint64_t s = (g - 1) * (kPerGroup + 1) + 1; s <= (g - 1) * (kPerGroup + 1) + kPerGroup; ++s) {
      if (sender.outcome(s) == ScanOutcome::kStored) expected.push_back(s);
    }
    CHECK(got.scan_ids == expected);
    for (std::size_t i = 0; i < got.members.size(); ++i) CHECK(got.members[i].classification.distances(0) == static_cast<double>(got.scan_ids[i]));
    const auto same = std::find_if(replayed.begin(), replayed.end(), [&](const SessionGroup& r) { return r.end.group == g; });
    REQUIRE(same != replayed.end());
    CHECK(same->scan_ids == got.scan_ids);  // replay decides on the same scans
  }
  CHECK(ended >= kGroups - 1);
  CHECK(loop.decisions() == static_cast<std::uint64_t>(ended));
  CHECK(loop.pending_groups() == 0);
  for (const JournalRecord& r : contents->records) CHECK(r.group == (r.scan_id % (kPerGroup + 1) == 0 ? 0 : (r.scan_id - 1) / (kPerGroup + 1) + 1));
  fs::remove(path);
}

TEST_CASE("groups: HELLO negotiates the version — a version-1 scanner sends no group ids, a version-1 host gets no GROUP_END") {
  // A scanner of version 1 against this host: the scans arrive ungrouped, its group end fails.
  {
    const fs::path path = temp_journal("v1_sender");
    auto journal = Journal::open(path);
    REQUIRE(journal.ok());
    LoopbackLink link;
    ScanSender sender({.highest_version = 1});
    sender.enqueue(5, PayloadFormat::kGlb, payload_for(5, 100), 5);  // scan 5 in group 5: ids of two kinds
    sender.end_group(5);
    Decided decided;
    SessionLoop loop(*journal, link.host(), fake_processor(), {}, deciding(decided));
    run(sender, loop, link);
    CHECK(sender.version() == 1);
    CHECK(loop.receiver().version() == 1);
    CHECK(sender.outcome(5) == ScanOutcome::kStored);
    CHECK(sender.failure(5).empty());
    CHECK(sender.group_outcome(5) == ScanOutcome::kFailed);
    CHECK(sender.group_failure(5).find("version 1") != std::string::npos);
    CHECK(read_journal(path)->records.at(0).group == 0);
    CHECK(decided.times.empty());
    fs::remove(path);
  }
  // This scanner against a host that answers HELLO with 1..1: SCAN_BEGIN in version 1's form.
  LoopbackLink link;
  ScanSender sender;
  sender.enqueue(1, PayloadFormat::kGlb, payload_for(1, 100), 5);
  sender.end_group(5);
  FrameReader host;
  auto next_frame = [&]() -> std::optional<Frame> {
    for (int step = 0; step < 100; ++step) {
      sender.poll(link.device());
      link.step();
      while (true) {
        auto packet = link.host().receive();
        REQUIRE(packet.ok());
        if (!packet->has_value()) break;
        REQUIRE(host.push(**packet).ok());
        if (auto f = host.next()) return f;
      }
    }
    return std::nullopt;
  };
  auto hello = next_frame();
  REQUIRE(hello);
  REQUIRE(hello->type == FrameType::kHello);
  CHECK(decode_hello(hello->payload)->highest == kHighestSessionVersion);
  REQUIRE(link.host().send(*encode_frame(Frame{FrameType::kHello, 1, encode(Hello{1, 1, kMaxChunkBytes, "old host"})})).ok());
  auto begin = next_frame();
  REQUIRE(begin);
  CHECK(sender.version() == 1);
  REQUIRE(begin->type == FrameType::kScanBegin);
  CHECK(begin->payload.size() == encode(ScanBegin{}, 1).size());
}

TEST_CASE("groups: the host opens and ends its own groups, a failed scan is listed, a host restarted within a group decides on all its scans") {
  const fs::path path = temp_journal("host");
  {
    auto journal = Journal::open(path);
    REQUIRE(journal.ok());
    LoopbackLink link;
    ScanSender sender({.highest_version = 1});  // a scanner that knows no groups
    for (std::uint64_t id = 1; id <= 3; ++id) sender.enqueue(id, PayloadFormat::kGlb, payload_for(id, 2000));
    Decided decided;
    SessionLoop loop(*journal, link.host(), fake_processor({2}), {}, deciding(decided));
    auto group = loop.begin_group("patient 7");
    REQUIRE(group.ok());
    CHECK((*group & kHostGroupBit) != 0);
    run(sender, loop, link);
    REQUIRE(loop.end_group(*group).ok());
    REQUIRE(decided.times[*group] == 1);
    const SessionGroup& g = decided.groups[*group];
    CHECK(g.end.name == "patient 7");
    CHECK(g.end.declared_scans == 3);
    CHECK(g.scan_ids == std::vector<std::uint64_t>{1, 3});
    REQUIRE(g.failed.size() == 1);
    CHECK(g.failed[0].first == 2);
    CHECK(g.failed[0].second.find("cannot decode scan 2") != std::string::npos);
    CHECK(loop.end_group(*group).ok());  // ended already: no second decision
    CHECK(decided.times[*group] == 1);
    CHECK(loop.end_group(kHostGroupBit | 999).code() == ErrorCode::kNotFound);
  }
  // A second session into the journal numbers its host groups after the first's.
  {
    auto journal = Journal::open(path);
    REQUIRE(journal.ok());
    LoopbackLink link;
    SessionLoop loop(*journal, link.host(), fake_processor());
    auto group = loop.begin_group();
    REQUIRE(group.ok());
    CHECK(*group == (kHostGroupBit | 2));
  }
  fs::remove(path);
  // The host restarts after two of a group's three scans: the next session decides on all three.
  ScanSender sender({.timeout_steps = 4, .max_attempts = 1000});
  for (std::uint64_t id = 1; id <= 3; ++id) sender.enqueue(id, PayloadFormat::kGlb, payload_for(id, 2000), 4);
  sender.end_group(4, "set");
  LoopbackLink link;
  {
    auto journal = Journal::open(path);
    REQUIRE(journal.ok());
    SessionLoop loop(*journal, link.host(), fake_processor());
    for (int step = 0; step < 100000 && sender.outcome(2) != ScanOutcome::kStored; ++step) {
      sender.poll(link.device());
      REQUIRE(loop.poll().ok());
      link.step();
    }
    REQUIRE(sender.outcome(2) == ScanOutcome::kStored);
  }
  auto journal = Journal::open(path);
  REQUIRE(journal.ok());
  Decided decided;
  SessionLoop loop(*journal, link.host(), fake_processor(), {}, deciding(decided));
  run(sender, loop, link);
  REQUIRE(decided.times[4] == 1);
  CHECK(decided.groups[4].scan_ids == std::vector<std::uint64_t>{1, 2, 3});
  fs::remove(path);
}

TEST_CASE("groups: the journal keeps group ends through reopening and damage, and a format-2 journal is read, never appended to") {
  const fs::path path = temp_journal("records");
  {
    auto journal = Journal::open(path);
    REQUIRE(journal.ok());
    REQUIRE(journal->append(1, PayloadFormat::kGlb, payload_for(1, 50), nullptr, 9).ok());
    REQUIRE(journal->append_group_end({9, "mouth", 1, 0}).ok());
    REQUIRE(journal->append(2, PayloadFormat::kGlb, payload_for(2, 50)).ok());
    REQUIRE(journal->append_group_end({10, std::string(300, 'n'), 0, 0}).ok());
    CHECK(journal->group_end_of(9) != nullptr);
    CHECK(journal->append_group_end({0, "", 0, 0}).code() == ErrorCode::kInvalidArgument);
  }
  auto reopened = Journal::open(path);
  REQUIRE(reopened.ok());
  REQUIRE(reopened->group_end_of(9) != nullptr);
  CHECK(reopened->group_end_of(9)->name == "mouth");
  CHECK(reopened->group_end_of(10)->name.size() == kMaxGroupNameBytes);
  CHECK(reopened->recovered().records.at(0).group == 9);
  CHECK(reopened->recovered().records.at(1).group == 0);
  const auto clean = reopened->recovered();
  // A flipped byte in the first group end: it is skipped, the records after it are found.
  std::ifstream in(path, std::ios::binary);
  std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::vector<std::uint8_t> damaged = bytes;
  damaged[clean.group_ends[0].file_offset + 10] ^= 0x40;
  auto parsed = parse_journal(damaged);
  REQUIRE(parsed.ok());
  CHECK(parsed->group_ends.size() == 1);
  CHECK(parsed->group_ends[0].group == 10);
  CHECK(parsed->records.size() == 2);
  CHECK(parsed->skipped_bytes > 0);
  // Every cut of the file: a prefix of the same records and ends, never more.
  for (std::size_t cut = 1; cut < bytes.size(); cut += 7) {
    auto prefix = parse_journal(std::span(bytes).first(cut));
    if (!prefix.ok()) continue;  // inside the file header
    CHECK(prefix->records.size() <= 2);
    CHECK(prefix->group_ends.size() <= 2);
    for (const JournalGroupEnd& e : prefix->group_ends) CHECK(e.file_offset + 20 <= cut);
  }
  // Format 2: the same records under a format-2 header; a grouped record or a group end in it is damage.
  std::vector<std::uint8_t> v2 = encode_journal_header(new_file_header(2, "turnstyle 0.1 serve"));
  const auto plain = encode_journal_record(3, PayloadFormat::kGlb, payload_for(3, 40));
  const auto grouped = encode_journal_record(4, PayloadFormat::kGlb, payload_for(4, 40), nullptr, 9);
  v2.insert(v2.end(), plain.begin(), plain.end());
  v2.insert(v2.end(), grouped.begin(), grouped.end());
  const fs::path old = temp_journal("format2");
  std::ofstream(old, std::ios::binary).write(reinterpret_cast<const char*>(v2.data()), static_cast<std::streamsize>(v2.size()));
  auto read = read_journal(old);
  REQUIRE(read.ok());
  CHECK(read->header.format == 2);
  REQUIRE(read->records.size() == 1);
  CHECK(read->records[0].scan_id == 3);
  CHECK_FALSE(read->problems.empty());
  auto refused = Journal::open(old);
  REQUIRE_FALSE(refused.ok());
  CHECK(refused.status().message().find("format-2") != std::string::npos);
  fs::remove(old);
  fs::remove(path);
}

TEST_CASE("groups: for multi-step decisions the workers compute each scan's distances to its group's earlier scans as results come in") {
  const fs::path path = temp_journal("distances");
  auto journal = Journal::open(path);
  REQUIRE(journal.ok());
  LoopbackLink link;
  ScanSender sender;
  for (std::uint64_t id = 1; id <= 6; ++id) sender.enqueue(id, PayloadFormat::kGlb, payload_for(id, 300), 2);
  sender.end_group(2);
  Decided decided;
  SessionLoopOptions o = deciding(decided, 2);
  std::atomic<int> calls{0};
  o.member_distance = [&](const GroupMember& a, const GroupMember& b) -> Result<double> {
    ++calls;
    return std::abs(a.classification.distances(0) - b.classification.distances(0));  // |id_a − id_b|
  };
  SessionLoop loop(*journal, link.host(), fake_processor(), {}, o);
  run(sender, loop, link);
  REQUIRE(decided.times[2] == 1);
  const SessionGroup& g = decided.groups[2];
  REQUIRE(g.member_distances.rows() == 6);
  int known = 0;
  for (int a = 0; a < 6; ++a) {
    for (int b = 0; b < a; ++b) {
      if (std::isnan(g.member_distances(a, b))) continue;  // two scans that finished at once
      ++known;
      CHECK(g.member_distances(a, b) == doctest::Approx(std::abs(double(g.scan_ids[static_cast<std::size_t>(a)]) - double(g.scan_ids[static_cast<std::size_t>(b)]))));
      CHECK(g.member_distances(a, b) == g.member_distances(b, a));
    }
  }
  CHECK(known >= 10);  // of 15 pairs; each computed once
  CHECK(calls.load() == known);
  fs::remove(path);
}

TEST_CASE("groups: memory stays bounded — a group over its scan limit keeps the first, the oldest of too many open groups is dropped and says so at its end") {
  const fs::path path = temp_journal("bounds");
  auto journal = Journal::open(path);
  REQUIRE(journal.ok());
  LoopbackLink link;
  ScanSender sender;
  std::uint64_t id = 0;
  for (std::uint64_t g = 1; g <= 3; ++g) {
    for (int k = 0; k < 3; ++k) {
      ++id;
      sender.enqueue(id, PayloadFormat::kGlb, payload_for(id, 200), g);
    }
  }
  for (std::uint64_t g = 1; g <= 3; ++g) sender.end_group(g);
  Decided decided;
  SessionLoopOptions o = deciding(decided, 1);
  o.max_open_groups = 2;
  o.max_group_scans = 2;
  std::map<std::uint64_t, std::string> lines;
  o.on_decision = [&](std::uint64_t group, const std::string& json) { lines[group] = json; };
  SessionLoop loop(*journal, link.host(), fake_processor(), {}, o);
  run(sender, loop, link);
  REQUIRE(lines.size() == 3);
  CHECK(decided.times.count(1) == 0);  // dropped when group 3 opened
  CHECK(lines[1].find("\"type\":\"group_error\"") != std::string::npos);
  CHECK(lines[1].find("more than 2 groups were open at once") != std::string::npos);
  for (std::uint64_t g : {2, 3}) {
    REQUIRE(decided.times[g] == 1);
    CHECK(decided.groups[g].members.size() == 2);  // the scan limit
    REQUIRE(decided.groups[g].failed.size() == 1);
    CHECK(decided.groups[g].failed[0].second.find("not kept") != std::string::npos);
  }
  // The journal keeps all three groups whole: replay decides group 1 too.
  auto contents = read_journal(path);
  REQUIRE(contents.ok());
  const auto replayed = journal_groups(*contents, std::vector<std::optional<GroupMember>>(contents->records.size(), GroupMember{}), {});
  REQUIRE(replayed.size() == 3);
  CHECK(replayed[0].scan_ids == std::vector<std::uint64_t>{1, 2, 3});
  fs::remove(path);
}

TEST_CASE("groups: a decision request is checked before a session starts — the missing list, the model, top") {
  CHECK(*parse_function_list("6M,1I") == std::vector<std::string>{"6M", "1I"});
  CHECK(*parse_function_list("king") == std::vector<std::string>{"king"});
  for (const char* bad : {"", ",", "6M,", ",6M", "6M,,1I"}) CHECK(parse_function_list(bad).status().code() == ErrorCode::kInvalidArgument);
  Model model;
  model.function_names = {"pawn", "king"};
  CHECK(check_group_decisions({}, nullptr).ok());  // nothing asked, nothing needed
  CHECK(check_group_decisions({.sort = true}, nullptr).message().find("need a model") != std::string::npos);
  CHECK(check_group_decisions({.replace = {"king"}}, &model).ok());
  const Status unknown = check_group_decisions({.replace = {"queen"}}, &model);
  CHECK(unknown.message() == "missing function 'queen' is not one of the model's functions (pawn, king)");
  CHECK_FALSE(check_group_decisions({.replace = {"king"}, .top = 0}, &model).ok());
}

TEST_CASE("groups: decided against a library source, the lines are those of the library held whole, and a source that fails puts its error in each") {
  auto lib = std::make_shared<test::SyntheticLibrary>();
  test::fill_synthetic_library(*lib, 12, 6);
  REQUIRE(build_library_index(lib->store, lib->model).ok());
  const std::shared_ptr<const LibraryStore> store(lib, &lib->store);
  auto whole = library_as_model(*store, lib->model, 1u << 20, 2);
  REQUIRE(whole.ok());
  // A patient of a style the library does not hold, without f2; its members carry no model,
  // so the source's decision classifies them against its neighbourhood.
  SessionGroup g;
  g.end = {7, "patient", 5, 0};
  for (int f : {0, 1, 3, 4, 5}) {
    const ShapeFeatures features = synth::synthetic_shape_features(30, f, test::kSyntheticLibraryOptions, 7, 1);
    auto c = classify(*whole, features);
    REQUIRE(c.ok());
    g.scan_ids.push_back(static_cast<std::uint64_t>(100 + f));
    g.members.push_back({features, std::move(*c), {}});
  }
  const GroupDecisions d{.sort = true, .replace = {"f2"}, .top = 3};
  const std::vector<std::string> held = group_decision_lines(g, *whole, d);
  REQUIRE(held.size() == 2);
  CHECK_MESSAGE(held[0].find("\"error\"") == std::string::npos, held[0]);
  CHECK(held[1].find("\"error\"") == std::string::npos);
  auto every_style = library_model_source(store, lib->model, 1000, {.styles = 100});
  REQUIRE(every_style.ok());
  REQUIRE(dynamic_cast<const LibrarySource*>(every_style->get()) != nullptr);
  CHECK(group_decision_lines(g, **every_style, d) == held);
  // Three styles near the patient: the same first donor.
  auto near = library_model_source(store, lib->model, 1000, {.styles = 3});
  REQUIRE(near.ok());
  const std::vector<std::string> near_lines = group_decision_lines(g, **near, d);
  REQUIRE(near_lines.size() == 2);
  const auto first_donor = [](const std::string& line) {
    const std::size_t at = line.find("\"candidates\":[{");
    return at == std::string::npos ? std::string() : line.substr(at, line.find('}', at) - at);
  };
  CHECK_FALSE(first_donor(held[1]).empty());
  CHECK(first_donor(near_lines[1]) == first_donor(held[1]));
  // A source that cannot give a model: every line asked for, with its error and the group's head.
  auto tiny = library_model_source(store, lib->model, 1000, {.styles = 3, .max_shapes = 4});
  REQUIRE(tiny.ok());
  const std::vector<std::string> failed = group_decision_lines(g, **tiny, d);
  REQUIRE(failed.size() == 2);
  for (const std::string& line : failed) {
    CHECK(line.find("\"group\":7") != std::string::npos);
    CHECK(line.find("limit_exceeded") != std::string::npos);
  }
  CHECK(failed[1].find("\"missing\":\"f2\"") != std::string::npos);
}
