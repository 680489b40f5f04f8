// The libusb transport without hardware: real libusb over a umockdev-emulated scanner
// (usb_scanner_emulator.h). Every fault case must end in its expected error class, with the
// scan journaled byte-exact (or, after an unplug without replug, not at all), never corrupted,
// and within its timeout + 1 s.
#include <chrono>
#include <filesystem>
#include <set>
#include <string>
#include <thread>
#include <unistd.h>

#include <doctest/doctest.h>

#include "support/temp_path.h"

#include "turnstyle/random.h"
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

/// One scan of three 4 KiB chunks (five IN frames: BEGIN, 3 × CHUNK, END; five ACKs back)
/// through the emulated scanner with `fault`, until the firmware is done or `budget_ms` passes.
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
  const std::pair<int, const char*> positions[] = {{0, "first"}, {2, "middle"}, {4, "last"}};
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
  for (int urb = 0; urb < 5; ++urb) {
    InjectedFault in{UrbFault::kUnplug, true, urb};
    InjectedFault out{UrbFault::kUnplug, false, urb};
    cases.push_back({in, "unplug at IN URB " + std::to_string(urb), UsbFault::kUnplugged, false, false});
    cases.push_back({out, "unplug at OUT URB " + std::to_string(urb), UsbFault::kUnplugged, false, false});
    in.replug_after_ms = out.replug_after_ms = 100;
    cases.push_back({in, "unplug at IN URB " + std::to_string(urb) + ", replug, resend", UsbFault::kUnplugged, false, true});
    cases.push_back({out, "unplug at OUT URB " + std::to_string(urb) + ", replug, resend", UsbFault::kUnplugged, false, true});
  }
  for (int urb = 0; urb < 5; ++urb) {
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
