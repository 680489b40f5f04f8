// `turnstyle serve --usb VID:PID [--model MODEL] [--journal FILE] [...]`: the live session —
// scans from the scanner over USB, journaled, processed while the next arrives, results back
// to the scanner and on stdout as JSON lines. `turnstyle record --usb VID:PID -o FILE`: the
// same session without processing; the journal it writes is the recording `replay` reads.
#include <chrono>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <thread>

#include "cli.h"
#include "turnstyle/bridge/scan_result.h"
#include "turnstyle/bridge/session_loop.h"
#include "turnstyle/bridge/usb.h"

namespace turnstyle::cli {
namespace {

// The one piece of process-wide state: set by SIGINT/SIGTERM, read by the session loop.
volatile std::sig_atomic_t g_stop_signal = 0;
extern "C" void on_stop_signal(int) { g_stop_signal = 1; }

struct LiveOptions {
  bridge::UsbOptions usb;
  std::string journal;
  std::uint64_t max_scans = 0;  // stop after this many processed (0: until a signal)
  int idle_exit_ms = 0;         // stop after this long without the device (0: wait forever)
  unsigned workers = 1;
  std::size_t queue = 2;
};

Result<LiveOptions> live_options(const Args& args, const std::string& default_journal) {
  LiveOptions o;
  auto usb = args.value("--usb");
  if (!usb) return Status(ErrorCode::kInvalidArgument, "needs --usb VID:PID (the scanner's USB id, e.g. 1209:0005)");
  TS_ASSIGN_OR_RETURN(o.usb.device, bridge::parse_usb_device_id(*usb));
  auto integer = [&](const char* flag, long long lo, long long hi, long long fallback) -> Result<long long> {
    auto v = args.value(flag);
    if (!v) return fallback;
    try {
      std::size_t used = 0;
      const long long n = std::stoll(*v, &used);
      if (used == v->size() && n >= lo && n <= hi) return n;
    } catch (...) {
    }
    return Status(ErrorCode::kInvalidArgument, std::string(flag) + " takes an integer in " + std::to_string(lo) + "…" + std::to_string(hi));
  };
  TS_ASSIGN_OR_RETURN(const long long interface_number, integer("--interface", 0, 255, 0));
  TS_ASSIGN_OR_RETURN(const long long max_scans, integer("--max-scans", 0, 1LL << 40, 0));
  TS_ASSIGN_OR_RETURN(const long long idle_exit, integer("--exit-after-unplugged-ms", 0, 1LL << 30, 0));
  TS_ASSIGN_OR_RETURN(const long long workers, integer("--workers", 1, 64, 1));
  TS_ASSIGN_OR_RETURN(const long long queue, integer("--queue", 1, 64, 2));
  o.usb.interface_number = static_cast<int>(interface_number);
  o.max_scans = static_cast<std::uint64_t>(max_scans);
  o.idle_exit_ms = static_cast<int>(idle_exit);
  o.workers = static_cast<unsigned>(workers);
  o.queue = static_cast<std::size_t>(queue);
  o.journal = args.value("--journal").value_or(args.value("-o").value_or(default_journal));
  return o;
}

/// Runs the session until a signal, --max-scans or --exit-after-unplugged-ms; exit code.
int run_live(const LiveOptions& o, bridge::ScanProcessor process, bool print_results) {
  auto usb = bridge::UsbLink::open(o.usb);
  if (!usb.ok()) return fail(usb.status());
  auto journal = bridge::Journal::open(o.journal);
  if (!journal.ok()) return fail(journal.status());
  for (const std::string& p : journal->recovered().problems) std::cerr << "turnstyle: " << o.journal << ": " << p << '\n';
  std::signal(SIGINT, on_stop_signal);
  std::signal(SIGTERM, on_stop_signal);
  bridge::SessionLoopOptions lo;
  lo.workers = o.workers;
  lo.queue_capacity = o.queue;
  auto on_result = [&](std::uint64_t, const std::string& json) {
    if (print_results) std::cout << json << std::endl;
  };
  bridge::SessionLoop loop(*journal, **usb, std::move(process), on_result, lo);
  char id[16];
  std::snprintf(id, sizeof id, "%04x:%04x", o.usb.device.vendor, o.usb.device.product);
  std::cerr << "turnstyle: scanner " << id << " connected; journal " << o.journal << '\n';
  bool was_connected = true;
  auto unplugged_since = std::chrono::steady_clock::now();
  std::uint64_t reported = 0;
  while (!g_stop_signal) {
    Status s = loop.poll();
    if (!s.ok()) return fail(s);
    const bool connected = (*usb)->connected();
    if (connected != was_connected) {
      std::cerr << "turnstyle: scanner " << (connected ? "reconnected" : "unplugged; waiting for it to come back") << '\n';
      was_connected = connected;
      unplugged_since = std::chrono::steady_clock::now();
    }
    if (!connected && o.idle_exit_ms > 0 &&
        std::chrono::steady_clock::now() - unplugged_since > std::chrono::milliseconds(o.idle_exit_ms)) {
      std::cerr << "turnstyle: the scanner stayed unplugged; stopping\n";
      break;
    }
    if (!print_results && loop.stored() > reported) {
      reported = loop.stored();
      std::cerr << "turnstyle: " << reported << " scans recorded\n";
    }
    if (o.max_scans > 0 && loop.stored() >= o.max_scans && loop.finish(60'000)) break;
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  loop.finish(5'000);
  std::cerr << "turnstyle: " << loop.stored() << " scans stored, " << loop.processed() << " processed\n";
  return 0;
}

const std::vector<std::string> kLiveFlags = {"--usb", "--interface", "--journal", "--max-scans", "--exit-after-unplugged-ms",
                                             "--workers", "--queue"};

}  // namespace

int cmd_serve(const std::vector<std::string>& argv) {
  std::vector<std::string> with_value = kLiveFlags;
  with_value.push_back("--model");
  auto args = parse_args(argv, with_value, {});
  if (!args.ok()) return usage_error(args.status().message());
  if (!args->positional.empty()) return usage_error("serve takes no positional arguments");
  auto o = live_options(*args, "turnstyle-session.journal");
  if (!o.ok()) return usage_error(o.status().message());
  std::shared_ptr<const Model> model;
  if (auto m = args->value("--model")) {
    auto loaded = load_model(*m);
    if (!loaded.ok()) return fail(loaded.status());
    model = std::make_shared<const Model>(std::move(*loaded));
  }
  auto processor = std::make_shared<const Processor>(model ? Processor(model) : Processor(FeatureOptions{}));
  return run_live(*o, [processor](const bridge::JournalRecord& scan) { return bridge::scan_result_json(scan, *processor); }, true);
}

int cmd_record(const std::vector<std::string>& argv) {
  std::vector<std::string> with_value = kLiveFlags;
  with_value.push_back("-o");
  auto args = parse_args(argv, with_value, {});
  if (!args.ok()) return usage_error(args.status().message());
  if (!args->positional.empty()) return usage_error("record takes no positional arguments");
  if (!args->value("-o") && !args->value("--journal")) return usage_error("record needs -o FILE (the recording)");
  auto o = live_options(*args, "");
  if (!o.ok()) return usage_error(o.status().message());
  // Recording only: every scan is journaled and acknowledged; no result goes back.
  return run_live(*o, [](const bridge::JournalRecord&) { return std::string(); }, false);
}

}  // namespace turnstyle::cli
