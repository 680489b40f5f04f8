// The libusb transport without hardware: real libusb over a umockdev-emulated scanner
// (usb_scanner_emulator.h). Every fault case must end in its expected error class, with the
// scan journaled byte-exact (or, after an unplug without replug, not at all), never corrupted,
// and within its timeout + 1 s.
#include <chrono>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <thread>
#include <unistd.h>

#include <doctest/doctest.h>

#include "support/temp_path.h"

#include "turnstyle.h"
#include "turnstyle/base/random.h"
#include "turnstyle/bridge/session_loop.h"
#include "turnstyle/decide/model.h"
#include "turnstyle/io/gltf.h"
#include "turnstyle/io/mesh_io.h"
#include "turnstyle/synth/synthetic.h"
#include "usb_scanner_emulator.h"

namespace fs = std::filesystem;
using namespace turnstyle;
using namespace turnstyle::bridge;
using testing::InjectedFault;
using testing::UrbFault;
using Clock = std::chrono::steady_clock;

namespace {

/// Records the error class of every failing call on the wrapped UsbLink.
class FaultRecorder final : public Link {
 public:
  explicit FaultRecorder(UsbLink& usb) : usb_(usb) {}
  Status send(std::span<const std::uint8_t> p) override {
    Status s = usb_.send(p);
    if (!s.ok()) seen.insert(usb_.last_fault());
    return s;
  }
  Result<std::optional<Packet>> receive() override {
    auto r = usb_.receive();
    if (!r.ok()) seen.insert(usb_.last_fault());
    return r;
  }
  std::set<UsbFault> seen;

 private:
  UsbLink& usb_;
};

std::vector<std::uint8_t> payload(std::size_t n, std::uint64_t seed) {
  Rng rng(seed);
  std::vector<std::uint8_t> p(n);
  for (auto& b : p) b = static_cast<std::uint8_t>(rng.below(256));
  return p;
}

fs::path temp_journal(const std::string& name) { return test::temp_path("usb_" + name); }

struct CaseResult {
  std::set<UsbFault> seen;
  ScanOutcome outcome = ScanOutcome::kPending;
  bool journaled = false, journal_intact = true;
  std::uint64_t dropped_bytes = 0, bad_frames = 0, reconnects = 0;
  double seconds = 0;
  bool fired = false;
};

constexpr int kSendTimeoutMs = 150;

/// One scan of three 4 KiB chunks (six IN frames: HELLO, BEGIN, 3 × CHUNK, END; HELLO and five
/// ACKs back) through the emulated scanner with `fault`, until the firmware is done or
/// `budget_ms` passes.
CaseResult run_case(const InjectedFault& fault, const std::string& name, int budget_ms) {
  const std::vector<std::uint8_t> scan = payload(3 * 4096, 7);
  SenderOptions so;
  so.chunk_bytes = 4096;
  so.timeout_steps = 200;  // firmware polls happen on every host reap, so steps are short
  so.max_attempts = 100000;
  testing::EmulatedScanner scanner({{42, scan}}, fault, so);
  UsbOptions uo;
  uo.device = {testing::kEmulatedVendor, testing::kEmulatedProduct};
  uo.send_timeout_ms = kSendTimeoutMs;
  uo.reconnect_interval_ms = 20;
  auto usb = UsbLink::open(uo);
  REQUIRE_MESSAGE(usb.ok(), usb.status().message());
  FaultRecorder link(**usb);
  const fs::path jp = temp_journal(name);
  CaseResult r;
  {
    auto journal = Journal::open(jp);
    REQUIRE(journal.ok());
    ScanReceiver receiver(*journal, [](const JournalRecord&) { return std::string("{\"ok\":true}"); });
    const auto start = Clock::now();
    const auto deadline = start + std::chrono::milliseconds(budget_ms);
    while (Clock::now() < deadline && !scanner.firmware_idle()) {
      REQUIRE(receiver.poll(link).ok());
      scanner.tick();
      // Unplugged for good and reported as such: nothing more can happen.
      if (fault.fault == UrbFault::kUnplug && fault.replug_after_ms < 0 && link.seen.count(UsbFault::kUnplugged)) break;
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
    r.seconds = std::chrono::duration<double>(Clock::now() - start).count();
    r.dropped_bytes = receiver.reader().dropped_bytes();
    r.bad_frames = receiver.reader().bad_frames();
  }
  r.seen = link.seen;
  r.outcome = scanner.outcome(42);
  r.reconnects = (*usb)->reconnects();
  r.fired = scanner.fault_fired();
  auto records = read_journal(jp);
  REQUIRE(records.ok());
  for (const auto& rec : records->records) {
    if (rec.scan_id != 42) continue;
    r.journaled = true;
    r.journal_intact = r.journal_intact && rec.payload == scan;
  }
  fs::remove(jp);
  return r;
}

struct Expectation {
  InjectedFault fault;
  std::string name;
  UsbFault link_fault = UsbFault::kNone;  ///< the class the link must report (kNone: none)
  bool frame_dropped = false;             ///< the reassembler must have dropped damaged bytes
  bool stored = true;                     ///< the scan must reach the journal and be ACKed
};

std::vector<Expectation> fault_matrix() {
  std::vector<Expectation> cases;
  // URB 0 carries the HELLOs, 1 the scan's first frame, 5 its last.
  const std::pair<int, const char*> positions[] = {{0, "HELLO"}, {1, "first"}, {3, "middle"}, {5, "last"}};
  for (const auto& [urb, where] : positions) {
    const std::string at = std::string(" at the ") + where + " URB";
    cases.push_back({{UrbFault::kStall, true, urb}, "IN stall" + at, UsbFault::kStall, false, true});
    cases.push_back({{UrbFault::kStall, false, urb}, "OUT stall" + at, UsbFault::kStall, false, true});
    cases.push_back({{UrbFault::kTimeout, false, urb}, "OUT timeout" + at, UsbFault::kTimeout, false, true});
    cases.push_back({{UrbFault::kOverflow, true, urb}, "IN overflow" + at, UsbFault::kOverflow, false, true});
    cases.push_back({{UrbFault::kShort, true, urb}, "short IN packet" + at, UsbFault::kNone, true, true});
    cases.push_back({{UrbFault::kZeroLength, true, urb}, "zero-length IN packet" + at, UsbFault::kNone, false, true});
    cases.push_back({{UrbFault::kOversizeLength, true, urb}, "oversized declared length" + at, UsbFault::kNone, true, true});
    cases.push_back({{UrbFault::kDuplicate, true, urb}, "duplicated frame" + at, UsbFault::kNone, false, true});
  }
  for (int urb = 0; urb < 6; ++urb) {
    InjectedFault in{UrbFault::kUnplug, true, urb};
    InjectedFault out{UrbFault::kUnplug, false, urb};
    cases.push_back({in, "unplug at IN URB " + std::to_string(urb), UsbFault::kUnplugged, false, false});
    cases.push_back({out, "unplug at OUT URB " + std::to_string(urb), UsbFault::kUnplugged, false, false});
    in.replug_after_ms = out.replug_after_ms = 100;
    cases.push_back({in, "unplug at IN URB " + std::to_string(urb) + ", replug, resend", UsbFault::kUnplugged, false, true});
    cases.push_back({out, "unplug at OUT URB " + std::to_string(urb) + ", replug, resend", UsbFault::kUnplugged, false, true});
  }
  for (int urb = 0; urb < 6; ++urb) {
    for (std::size_t byte : {std::size_t{5}, std::size_t{1000}}) {
      cases.push_back({{UrbFault::kBitFlip, true, urb, byte},
                       "bit flip in IN URB " + std::to_string(urb) + " byte " + std::to_string(byte), UsbFault::kNone, true, true});
    }
    cases.push_back({{UrbFault::kBitFlip, false, urb, 9}, "bit flip in OUT URB " + std::to_string(urb), UsbFault::kNone, false, true});
  }
  return cases;
}

}  // namespace

TEST_CASE("usb: without the umockdev preload the tests say so instead of passing silently") {
  if (testing::umockdev_preloaded()) return;
  FAIL("run under umockdev-wrapper (CTest does); LD_PRELOAD has no libumockdev-preload");
}

TEST_CASE("usb: a missing device, a bad id and bad options are errors, not crashes") {
  REQUIRE(testing::umockdev_preloaded());
  testing::EmulatedScanner scanner({}, {});
  UsbOptions o;
  o.device = {0x1209, 0x0006};  // not on the emulated bus
  auto missing = UsbLink::open(o);
  REQUIRE_FALSE(missing.ok());
  CHECK(missing.status().code() == ErrorCode::kNotFound);
  CHECK(missing.status().message().find("1209:0006") != std::string::npos);
  o.device = {testing::kEmulatedVendor, testing::kEmulatedProduct};
  o.interface_number = 3;  // the device has only interface 0
  CHECK_FALSE(UsbLink::open(o).ok());
  o.interface_number = 0;
  o.send_timeout_ms = 0;
  CHECK(UsbLink::open(o).status().code() == ErrorCode::kInvalidArgument);
  CHECK(parse_usb_device_id("1209:0005")->product == 0x0005);
  CHECK(format_usb_device_id(*parse_usb_device_id("0x1D50:6150")) == "1d50:6150");
  CHECK(parse_usb_device_id("0x1209:0x0005")->vendor == 0x1209);
  for (const char* bad : {"", "1209", "1209:", ":0005", "12345:1", "zz:00", "1209:0005:1"}) CHECK_FALSE(parse_usb_device_id(bad).ok());
}

TEST_CASE("usb: a clean scan goes through enumeration, claim and bulk transfers byte-exact") {
  REQUIRE(testing::umockdev_preloaded());
  const CaseResult r = run_case({}, "clean", 5000);
  CHECK(r.outcome == ScanOutcome::kStored);
  CHECK(r.journaled);
  CHECK(r.journal_intact);
  CHECK(r.seen.empty());
  CHECK(r.dropped_bytes == 0);
}

TEST_CASE("usb: over 50 injected faults every case ends in its error class, intact, within its timeout + 1 s") {
  REQUIRE(testing::umockdev_preloaded());
  const std::vector<Expectation> cases = fault_matrix();
  REQUIRE(cases.size() >= 50);
  const int rounds = std::getenv("TURNSTYLE_USB_ROUNDS") ? std::atoi(std::getenv("TURNSTYLE_USB_ROUNDS")) : 1;
  REQUIRE_MESSAGE(rounds >= 1, "TURNSTYLE_USB_ROUNDS must be a positive count");
  const char* only = std::getenv("TURNSTYLE_USB_CASE");
  int checked = 0;
  for (int round = 0; round < rounds; ++round) {
    for (const Expectation& e : cases) {
      CAPTURE(e.name);
      CAPTURE(round);
      // The budget: the OUT timeout (at most one per case) and a replug, plus one second.
      const int budget_ms = kSendTimeoutMs + 150 + 1000;
      if (only && e.name.find(only) == std::string::npos) continue;
      if (std::getenv("TURNSTYLE_USB_VERBOSE")) std::fprintf(stderr, "case %s\n", e.name.c_str());
      const CaseResult r = run_case(e.fault, std::to_string(round) + "_" + std::to_string(checked), budget_ms);
      CHECK(r.fired);
      // Ends within its budget; an OUT transfer already under way may finish its own timeout.
      CHECK(r.seconds <= (budget_ms + kSendTimeoutMs) / 1000.0 + 0.1);
      CHECK(r.journal_intact);  // never a corrupted payload
      if (e.link_fault != UsbFault::kNone) {
        CHECK_MESSAGE(r.seen.count(e.link_fault) == 1, "expected ", usb_fault_name(e.link_fault));
      } else {
        CHECK(r.seen.empty());
      }
      if (e.frame_dropped) CHECK(r.dropped_bytes > 0);
      if (e.stored) {
        CHECK(r.outcome == ScanOutcome::kStored);
        CHECK(r.journaled);
      } else {
        CHECK(r.outcome != ScanOutcome::kStored);  // never acknowledged without the host having it
      }
      if (e.fault.fault == UrbFault::kUnplug && e.fault.replug_after_ms >= 0) CHECK(r.reconnects >= 1);
      ++checked;
    }
  }
  MESSAGE(checked, " fault cases checked");
  // A filter that matches nothing, or a matrix that lost its cases, fails instead of passing.
  REQUIRE_MESSAGE(checked > 0, "no fault case ran", only ? std::string(" (TURNSTYLE_USB_CASE='") + only + "')" : std::string());
  if (!only) CHECK(checked == static_cast<int>(cases.size()) * rounds);
}

namespace {

/// Set `s`'s piece `f` as a scanner would send it (GLB) and its features for training.
std::vector<std::uint8_t> chess_scan(int s, int f) {
  const synth::ChessStyle style = synth::random_chess_style(3000 + static_cast<std::uint64_t>(s));
  auto glb = io::encode_glb(synth::scanned_chess_piece(static_cast<synth::ChessPiece>(f), style, 97 * static_cast<std::uint64_t>(s) + static_cast<std::uint64_t>(f)));
  REQUIRE(glb.ok());
  return *glb;
}

/// A model file of sets 1–3 (outline only), trained through the library's own API.
std::string chess_model_file() {
  FeatureOptions features;
  features.descriptors = false;
  const Processor processor(features);
  std::vector<TrainingShape> shapes;
  for (int s = 1; s <= 3; ++s) {
    for (int f = 0; f < synth::kChessPieces; ++f) {
      auto mesh = io::decode_mesh(chess_scan(s, f));
      REQUIRE(mesh.ok());
      auto shape = processor.features(mesh->mesh);
      REQUIRE(shape.ok());
      shapes.push_back({"set" + std::to_string(s) + "_" + synth::chess_piece_name(static_cast<synth::ChessPiece>(f)), "set" + std::to_string(s),
                        synth::chess_piece_name(static_cast<synth::ChessPiece>(f)), std::move(*shape)});
    }
  }
  auto model = train_model(std::move(shapes), features, {.metrics = MetricSet::kOutline});
  REQUIRE(model.ok());
  const fs::path path = test::temp_path("usb_chess", ".model");
  const std::vector<std::uint8_t> bytes = serialize(*model);
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  return path.string();
}

/// The function a decision line gives the scan `id` ("" when it has none).
std::string function_of_scan(const std::string& decision, std::uint64_t id) {
  const std::size_t at = decision.find("{\"scan_id\":" + std::to_string(id) + ",");
  if (at == std::string::npos) return {};
  const std::size_t f = decision.find("\"function\":\"", at);
  return f == std::string::npos ? std::string() : decision.substr(f + 12, decision.find('"', f + 12) - f - 12);
}

struct Delivered {
  std::vector<std::string> results, decisions;
};

}  // namespace

TEST_CASE("usb: the C API end to end — an emulated scanner's set is labelled by a model and sorted as a group, the scanner's own or the host's") {
  REQUIRE(testing::umockdev_preloaded());
  const std::string model_path = chess_model_file();
  char error[512] = {0};
  turnstyle_model* model = nullptr;
  REQUIRE_MESSAGE(turnstyle_model_load(model_path.c_str(), &model, error, sizeof error) == TURNSTYLE_OK, error);
  // Set 4, out of order: scan id → piece.
  const std::vector<std::pair<std::uint64_t, int>> order = {{11, 3}, {12, 0}, {13, 4}, {14, 2}, {15, 1}};
  std::vector<std::pair<std::uint64_t, std::vector<std::uint8_t>>> scans;
  for (const auto& [id, f] : order) scans.emplace_back(id, chess_scan(4, f));
  for (const bool host_group : {false, true}) {
    CAPTURE(host_group);
    SenderOptions so;
    so.chunk_bytes = 16 * 1024;
    so.timeout_steps = 200;
    so.max_attempts = 100000;
    testing::EmulatedScanner scanner(scans, {}, so, host_group ? 0 : 7, host_group ? "" : "set4");
    turnstyle_session_options options;
    turnstyle_session_options_default(&options);
    options.model = model;
    options.group_sort = 1;
    options.workers = 2;
    const fs::path journal = test::temp_path(host_group ? "usb_c_api_host" : "usb_c_api_scanner");
    turnstyle_session* session = nullptr;
    // An unknown missing function is refused before anything is opened.
    options.group_replace = "dragon";
    CHECK(turnstyle_session_open_usb(testing::kEmulatedVendor, testing::kEmulatedProduct, journal.c_str(), &options, &session, error,
                                     sizeof error) == TURNSTYLE_E_INVALID_ARGUMENT);
    CHECK(std::string(error).find("'dragon'") != std::string::npos);
    CHECK_FALSE(fs::exists(journal));
    options.group_replace = nullptr;
    REQUIRE_MESSAGE(turnstyle_session_open_usb(testing::kEmulatedVendor, testing::kEmulatedProduct, journal.c_str(), &options, &session,
                                               error, sizeof error) == TURNSTYLE_OK,
                    error);
    Delivered delivered;
    turnstyle_session_set_callback(
        session, [](void* user, uint64_t, const char* json, size_t) { static_cast<Delivered*>(user)->results.emplace_back(json); }, &delivered);
    uint64_t group = 0;
    if (host_group) REQUIRE(turnstyle_session_group_begin(session, "set4", &group) == TURNSTYLE_OK);
    const auto deadline = Clock::now() + std::chrono::seconds(120);
    while (Clock::now() < deadline && (delivered.results.size() < scans.size() || !scanner.firmware_idle())) {
      REQUIRE(turnstyle_session_poll(session, 5) == TURNSTYLE_OK);
      scanner.tick();
    }
    REQUIRE(delivered.results.size() == scans.size());
    if (host_group) {
      CHECK((group & kHostGroupBit) != 0);
      REQUIRE(turnstyle_session_group_end(session, group) == TURNSTYLE_OK);
    } else {
      group = 7;
      CHECK(scanner.group_outcome(7) == ScanOutcome::kStored);
    }
    // The decision, by polling; a buffer too small keeps it queued.
    std::string decision;
    for (int i = 0; i < 1000 && decision.empty(); ++i) {
      REQUIRE(turnstyle_session_poll(session, 5) == TURNSTYLE_OK);
      uint64_t decided_group = 0;
      size_t length = 0;
      char tiny[4];
      if (turnstyle_session_next_decision(session, &decided_group, tiny, sizeof tiny, &length) != TURNSTYLE_E_LIMIT_EXCEEDED) continue;
      std::vector<char> buffer(length + 1);
      REQUIRE(turnstyle_session_next_decision(session, &decided_group, buffer.data(), buffer.size(), &length) == TURNSTYLE_OK);
      CHECK(decided_group == group);
      decision.assign(buffer.data(), length);
    }
    REQUIRE_FALSE(decision.empty());
    CHECK(decision.find("\"type\":\"group_sort\"") != std::string::npos);
    CHECK(decision.find("\"name\":\"set4\"") != std::string::npos);
    for (const std::string& r : delivered.results) CHECK(r.find("\"style\":\"set") != std::string::npos);  // every scan labelled
    for (const auto& [id, f] : order) CHECK(function_of_scan(decision, id) == synth::chess_piece_name(static_cast<synth::ChessPiece>(f)));
    turnstyle_session_close(session);
    if (host_group) {
      fs::remove(journal);
      continue;
    }
    // The recording of the session replays to the same decision through the C API.
    options.workers = 1;
    REQUIRE(turnstyle_session_open_recording(journal.c_str(), &options, &session, error, sizeof error) == TURNSTYLE_OK);
    CHECK(turnstyle_session_group_begin(session, nullptr, &group) == TURNSTYLE_E_UNSUPPORTED);
    turnstyle_session_set_callback(session, [](void*, uint64_t, const char*, size_t) {}, nullptr);
    turnstyle_session_set_decision_callback(
        session, [](void* user, uint64_t, const char* json, size_t) { static_cast<Delivered*>(user)->decisions.emplace_back(json); }, &delivered);
    while (!turnstyle_session_done(session)) REQUIRE(turnstyle_session_poll(session, 0) == TURNSTYLE_OK);
    turnstyle_session_close(session);
    REQUIRE(delivered.decisions.size() == 1);
    CHECK(delivered.decisions[0] == decision);
    fs::remove(journal);
  }
  turnstyle_model_free(model);
  fs::remove(model_path);
}
