// `turnstyle serve --usb VID:PID [--model MODEL | --library DB] [--journal FILE] [...]`: the live session —
// scans from the scanner over USB, journaled, processed while the next arrives, results back
// to the scanner and on stdout as JSON lines. `turnstyle record --usb VID:PID -o FILE`: the
// same session without processing; the journal it writes is the recording `replay` reads.
// With --simulate FILE... the scanner is the firmware simulator over a loopback link; with
// --playback CAPTURE it is a wire recording that --capture FILE made of an earlier session;
// with --link-fd N it is whatever holds the other end of the SOCK_SEQPACKET socket a supervisor
// passed on descriptor N (the session ends when that end closes).
#include <chrono>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <thread>

#include "cli.h"
#include "results_json.h"
#include "turnstyle/base/version.h"
#include "turnstyle/bridge/scan_result.h"
#include "turnstyle/bridge/session_loop.h"
#include "turnstyle/bridge/usb.h"
#include "turnstyle/bridge/wire_recording.h"
#include "turnstyle/io/draco.h"

namespace turnstyle::cli {
namespace {

// The one piece of process-wide state: set by SIGINT/SIGTERM, read by the session loop.
volatile std::sig_atomic_t g_stop_signal = 0;
extern "C" void on_stop_signal(int) { g_stop_signal = 1; }

struct LiveOptions {
  bridge::UsbOptions usb;
  std::string journal;
  std::string capture;   // --capture: a wire recording of everything the host received and sent
  std::string playback;  // --playback: the scanner's side of such a recording instead of USB
  int link_fd = -1;      // --link-fd: an inherited socket to the scanner instead of USB
  std::uint64_t max_scans = 0;  // stop after this many processed (0: until a signal)
  int idle_exit_ms = 0;         // stop after this long without the device (0: wait forever)
  unsigned workers = 1;
  std::size_t queue = 2;
  long group_size = -1;    // --simulate: meshes per group (-1: all in one, 0: no groups)
  std::string group_name;  // --simulate: the groups' name (their set's or patient's style)
};

Result<LiveOptions> live_options(const Args& args, const std::string& default_journal) {
  LiveOptions o;
  auto usb = args.value("--usb");
  if (int(usb.has_value()) + int(args.has("--simulate")) + int(args.value("--playback").has_value()) +
          int(args.value("--link-fd").has_value()) != 1) {
    return Status(ErrorCode::kInvalidArgument,
                  "needs one of --usb VID:PID (the scanner's USB id, e.g. 1209:0005), --simulate FILE..., --playback CAPTURE or --link-fd N");
  }
  o.capture = args.value("--capture").value_or("");
  o.playback = args.value("--playback").value_or("");
  if (args.has("--simulate") && args.positional.empty()) return Status(ErrorCode::kInvalidArgument, "--simulate needs mesh files");
  if (!args.has("--simulate") && !args.positional.empty()) return Status(ErrorCode::kInvalidArgument, "unexpected " + args.positional[0]);
  if (usb) {
    TS_ASSIGN_OR_RETURN(o.usb.device, bridge::parse_usb_device_id(*usb));
  }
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
  TS_ASSIGN_OR_RETURN(const long long link_fd, integer("--link-fd", 0, 1 << 20, -1));
  TS_ASSIGN_OR_RETURN(const long long group_size, integer("--group-size", 0, 1 << 20, -1));
  if ((args.value("--group-size") || args.value("--group-name")) && !args.has("--simulate")) {
    return Status(ErrorCode::kInvalidArgument, "--group-size and --group-name go with --simulate (a scanner groups its own scans)");
  }
  o.group_size = static_cast<long>(group_size);
  o.group_name = args.value("--group-name").value_or("");
  if (o.group_name.size() > bridge::kMaxGroupNameBytes) return Status(ErrorCode::kInvalidArgument, "--group-name over 255 bytes");
  o.link_fd = static_cast<int>(link_fd);
  o.usb.interface_number = static_cast<int>(interface_number);
  o.max_scans = static_cast<std::uint64_t>(max_scans);
  o.idle_exit_ms = static_cast<int>(idle_exit);
  o.workers = static_cast<unsigned>(workers);
  o.queue = static_cast<std::size_t>(queue);
  o.journal = args.value("--journal").value_or(args.value("-o").value_or(default_journal));
  return o;
}

/// The scanner side when --simulate FILE... replaces the device: the firmware simulator
/// sends the files over an in-process loopback link, numbered from first_id on, in groups of
/// group_size (-1: one group; 0: none) numbered from first_group on.
struct Simulation {
  bridge::LoopbackLink link;
  bridge::ScanSender sender;
  std::uint64_t first_id = 1;
  std::vector<std::uint64_t> groups;
  std::map<std::uint64_t, std::string> sources;  // scan id → file
};

Result<std::unique_ptr<Simulation>> simulation(const std::vector<std::string>& files, std::uint64_t first_id, std::uint64_t first_group,
                                               long group_size, const std::string& group_name) {
  auto sim = std::make_unique<Simulation>();
  sim->first_id = first_id;
  std::uint64_t id = first_id;
  const std::size_t per_group = group_size < 0 ? files.size() : static_cast<std::size_t>(group_size);
  for (std::size_t i = 0; i < files.size(); ++i) {
    const std::string& f = files[i];
    std::ifstream in(f, std::ios::binary);
    if (!in) return Status(ErrorCode::kNotFound, "cannot open " + f);
    std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::uint64_t group = per_group > 0 ? first_group + i / per_group : 0;
    if (group != 0 && (sim->groups.empty() || sim->groups.back() != group)) sim->groups.push_back(group);
    sim->sources[id] = f;
    sim->sender.enqueue(id++, bridge::PayloadFormat::kAuto, std::move(bytes), group);
    if (group != 0 && (i + 1 == files.size() || (i + 1) % per_group == 0)) sim->sender.end_group(group, group_name);
  }
  return sim;
}

/// Runs the session until a signal, --max-scans, --exit-after-unplugged-ms, the end of a
/// simulation or a journal that cannot store a scan; exit code: 0 when every scan came through,
/// kExitScansFailed when the session ran but a scan failed (or processing did not finish), 1
/// when the session itself failed (the journal refused or stopped storing).
int run_live(const LiveOptions& o, const std::vector<std::string>& simulate, bridge::ScanProcessor process, bool print_results,
             const std::string& program, std::shared_ptr<const ModelSource> model = nullptr, const bridge::GroupDecisions& decisions = {}) {
  // What only reads comes first (an inherited socket, a wire capture), then the journal, then
  // the device: a file that is not ours is refused before anything is created or claimed.
  std::unique_ptr<bridge::SocketLink> socket;
  std::unique_ptr<bridge::PlaybackLink> playback;
  if (o.link_fd >= 0) {
    auto adopted = bridge::SocketLink::adopt(o.link_fd);
    if (!adopted.ok()) return fail(adopted.status());
    socket = std::make_unique<bridge::SocketLink>(std::move(*adopted));
  } else if (!o.playback.empty()) {
    auto wire = bridge::read_wire_recording(o.playback);
    if (!wire.ok()) return fail(wire.status());
    if (wire->damaged_tail) std::cerr << "turnstyle: " << o.playback << ": " << wire->problem << '\n';
    playback = std::make_unique<bridge::PlaybackLink>(std::move(*wire));
  }
  const std::string creator = std::string("turnstyle ") + version_string() + " " + program;  // in the files' headers
  auto journal = bridge::Journal::open(o.journal, {}, creator);
  if (!journal.ok()) return fail(journal.status());
  for (const std::string& p : journal->recovered().problems) std::cerr << "turnstyle: " << o.journal << ": " << p << '\n';
  std::unique_ptr<bridge::UsbLink> usb;
  std::unique_ptr<Simulation> sim;
  if (!simulate.empty()) {
    // A simulated scanner keeps no count across sessions: its scans are numbered after the
    // journal's last, so a second session's scans are new ones, not resends of the first's.
    std::uint64_t last_id = 0, last_group = 0;
    for (const bridge::JournalRecord& r : journal->recovered().records) {
      last_id = std::max(last_id, r.scan_id);
      if (!(r.group & bridge::kHostGroupBit)) last_group = std::max(last_group, r.group);
    }
    for (const bridge::JournalGroupEnd& g : journal->recovered().group_ends) {
      if (!(g.group & bridge::kHostGroupBit)) last_group = std::max(last_group, g.group);
    }
    auto made = simulation(simulate, last_id + 1, last_group + 1, o.group_size, o.group_name);
    if (!made.ok()) return fail(made.status());
    sim = std::move(*made);
  } else if (!socket && !playback) {
    auto opened = bridge::UsbLink::open(o.usb);
    if (!opened.ok()) return fail(opened.status());
    usb = std::move(*opened);
  }
  bridge::Link* source = usb        ? static_cast<bridge::Link*>(usb.get())
                         : playback ? static_cast<bridge::Link*>(playback.get())
                         : socket   ? static_cast<bridge::Link*>(socket.get())
                                    : &sim->link.host();
  std::optional<bridge::RecordingLink> capture;
  if (!o.capture.empty()) {
    auto opened = bridge::RecordingLink::open(*source, o.capture, creator);
    if (!opened.ok()) return fail(opened.status());
    capture.emplace(std::move(*opened));
  }
  bridge::Link& link = capture ? static_cast<bridge::Link&>(*capture) : *source;
  std::signal(SIGINT, on_stop_signal);
  std::signal(SIGTERM, on_stop_signal);
  std::signal(SIGXFSZ, SIG_IGN);  // a file-size limit fails the append (a storage error), not the process
  bridge::SessionLoopOptions lo;
  lo.workers = o.workers;
  lo.queue_capacity = o.queue;
  lo.wait_for_room = playback != nullptr;  // the recorded scanner would not resend a refused scan
  std::uint64_t failed_results = 0;
  auto on_result = [&](std::uint64_t, const std::string& json) {
    failed_results += nlohmann::json::parse(json, nullptr, false).contains("error");
    if (print_results) std::cout << json << std::endl;
  };
  std::uint64_t failed_decisions = 0;
  if (model && decisions.any()) {
    const std::map<std::uint64_t, std::string>* sources = sim ? &sim->sources : nullptr;
    lo.decide = [model, decisions, sources](const bridge::SessionGroup& g) { return bridge::group_decision_lines(g, *model, decisions, sources); };
    if (decisions.multistep) {
      lo.member_distance = [model](const GroupMember& a, const GroupMember& b) { return member_distance(model->metric(), a, b); };
    }
    lo.on_decision = [&](std::uint64_t, const std::string& json) {
      failed_decisions += nlohmann::json::parse(json, nullptr, false).contains("error");
      std::cout << json << std::endl;
    };
  }
  bridge::SessionLoop loop(*journal, link, std::move(process), on_result, lo);
  if (usb) {
    std::cerr << "turnstyle: scanner " << bridge::format_usb_device_id(o.usb.device) << " connected; journal " << o.journal << '\n';
  }
  bool was_connected = true;
  auto unplugged_since = std::chrono::steady_clock::now();
  std::uint64_t reported = 0;
  while (!g_stop_signal) {
    if (sim) {
      sim->sender.poll(sim->link.device());
      sim->link.step();
    }
    Status s = loop.poll();
    if (!s.ok()) return fail(s);
    if (!loop.storage_error().ok()) {
      std::cerr << "turnstyle: the journal cannot store scans (" << loop.storage_error().message() << "); the scanner keeps the refused "
                << "scan; finishing the " << loop.stored() << " stored\n";
      break;
    }
    const bool connected = !usb || usb->connected();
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
    if (sim && sim->sender.idle()) break;
    if (playback && playback->finished()) break;
    if (socket && socket->peer_closed()) break;
    // A pause between polls (SessionLoop::run's): spinning took a core from the workers.
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  const int finish_ms = usb ? 5'000 : 600'000;
  const bool finished = loop.finish(finish_ms);
  std::uint64_t not_stored = 0;
  if (sim) {
    for (std::size_t i = 0; i < simulate.size(); ++i) {
      const std::uint64_t id = sim->first_id + i;
      if (sim->sender.outcome(id) == bridge::ScanOutcome::kStored) continue;
      ++not_stored;
      const std::string why = sim->sender.outcome(id) == bridge::ScanOutcome::kFailed ? sim->sender.failure(id) : "the session stopped first";
      std::cerr << "turnstyle: simulated scan " << id << " (" << simulate[i] << ") not stored: " << why << '\n';
    }
    for (const std::uint64_t g : sim->groups) {
      if (sim->sender.group_outcome(g) == bridge::ScanOutcome::kStored) continue;
      ++not_stored;
      std::cerr << "turnstyle: the end of simulated group " << g << " not stored: " << sim->sender.group_failure(g) << '\n';
    }
  }
  std::cerr << "turnstyle: " << loop.stored() << " scans stored, " << loop.processed() << " processed";
  if (failed_results > 0) std::cerr << ", " << failed_results << " failed";
  if (loop.decisions() > 0) std::cerr << "; " << loop.decisions() << " group decisions" << (failed_decisions ? ", " + std::to_string(failed_decisions) + " failed" : "");
  std::cerr << '\n';
  if (!loop.storage_error().ok()) return fail(loop.storage_error());
  if (!finished) {
    std::cerr << "turnstyle: processing did not finish within " << finish_ms / 1000 << " s: " << loop.stored() - loop.processed()
              << " stored scans unprocessed (replay the journal)\n";
  }
  return !finished || failed_results > 0 || not_stored > 0 || failed_decisions > 0 ? kExitScansFailed : 0;
}

const std::vector<std::string> kLiveFlags = {"--usb", "--interface", "--journal", "--max-scans", "--exit-after-unplugged-ms",
                                             "--workers", "--queue", "--capture", "--playback", "--link-fd", "--group-size", "--group-name"};

}  // namespace

int cmd_serve(const std::vector<std::string>& argv) {
  std::vector<std::string> with_value = kLiveFlags;
  with_value.insert(with_value.end(), kHeldModelFlags.begin(), kHeldModelFlags.end());
  with_value.insert(with_value.end(), kGroupDecisionFlags.begin(), kGroupDecisionFlags.end());
  std::vector<std::string> switches = kGroupDecisionSwitches;
  switches.push_back("--simulate");
  switches.push_back("--spectral");
  auto args = parse_args(argv, with_value, switches);
  if (!args.ok()) return usage_error(args.status().message());
  auto o = live_options(*args, "turnstyle-session.journal");
  if (!o.ok()) return usage_error(o.status().message());
  auto held = model_source(*args, o->workers);
  if (!held.ok()) return fail(held.status());
  const std::shared_ptr<const ModelSource> model = *held;
  auto decisions = group_decisions_flags(*args, model ? &model->metric() : nullptr);
  if (!decisions.ok()) return usage_error(decisions.status().message());
  decisions->threads = o->workers;
  if (model) std::cerr << "turnstyle serve: " << json::label_metric_line(model->metric().label_metric) << '\n';
  auto processor = std::make_shared<const Processor>(model ? Processor(model) : Processor(FeatureOptions{}));
  // One Draco decoder process for the session's scans (a crash or a bound still ends only it).
  auto draco = std::make_shared<io::DracoWorker>();
  (void)draco->start();  // now, before scans: a failed fork is reported again by the first decode
  return run_live(*o, args->positional,
                  [processor, draco](const bridge::JournalRecord& scan) {
                    return bridge::process_scan(scan, *processor, draco->read_options());
                  },
                  true,
                  "serve", model, *decisions);
}

int cmd_record(const std::vector<std::string>& argv) {
  std::vector<std::string> with_value = kLiveFlags;
  with_value.push_back("-o");
  auto args = parse_args(argv, with_value, {"--simulate"});
  if (!args.ok()) return usage_error(args.status().message());
  if (!args->value("-o") && !args->value("--journal")) return usage_error("record needs -o FILE (the recording)");
  auto o = live_options(*args, "");
  if (!o.ok()) return usage_error(o.status().message());
  // Recording only: every scan is journaled and acknowledged; no result goes back.
  return run_live(*o, args->positional, [](const bridge::JournalRecord&) { return std::string(); }, false, "record");
}

}  // namespace turnstyle::cli
