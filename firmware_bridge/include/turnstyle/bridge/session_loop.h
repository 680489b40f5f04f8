// The host's session loop: the I/O thread receives and journals scans (ScanReceiver) while
// worker threads process the ones already stored, so processing one scan overlaps receiving
// the next. The queue between them is bounded; when it is full the receiver NACKs busy and the
// scanner waits (back-pressure). Results go back as RESULT frames and to the host's callback,
// both on the I/O thread. A wire playback cannot resend what was refused, so there the
// receiver waits for room instead (wait_for_room). Scans belong to groups (the scanner's, by
// SCAN_BEGIN and GROUP_END, or the host's, begin_group/end_group); when a group has ended and
// its stored scans are processed, the decider turns it into decision lines (group_decision.h),
// on the I/O thread, from what processing kept of each scan.
#pragma once
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "turnstyle/bridge/group_decision.h"
#include "turnstyle/bridge/scan_result.h"
#include "turnstyle/bridge/session.h"

namespace turnstyle::bridge {

/// Turns one stored scan into its JSON result (and what a group decision needs of it); runs
/// on a worker thread, concurrently with other calls when workers > 1. An exception becomes an
/// {"error": ...} result.
using ScanProcessor = std::function<ProcessedScan(const JournalRecord& scan)>;
/// Receives each result on the I/O thread, after its RESULT frame was sent.
using ResultCallback = std::function<void(std::uint64_t scan_id, const std::string& json)>;
/// Turns an ended group, its stored scans processed, into decision lines (I/O thread).
using GroupDecider = std::function<std::vector<std::string>(const SessionGroup& group)>;
/// Receives each decision line on the I/O thread.
using DecisionCallback = std::function<void(std::uint64_t group, const std::string& json)>;

/// D_f between two scans of a group (group.h member_distance with the session's model).
using MemberDistance = std::function<Result<double>(const GroupMember& a, const GroupMember& b)>;

/// Group ids with this bit are the host's (begin_group); a scanner's are below it.
inline constexpr std::uint64_t kHostGroupBit = std::uint64_t{1} << 63;

struct SessionLoopOptions {
  std::size_t queue_capacity = 2;  ///< stored scans waiting for a worker (back-pressure beyond)
  unsigned workers = 1;            ///< processing threads (≥ 1)
  int idle_sleep_us = 200;         ///< run(): pause when a poll found nothing to do
  /// For a source that cannot resend (a wire playback: its scanner's packets are fixed): a
  /// completed scan waits on the I/O thread for a free queue slot instead of being NACKed busy.
  bool wait_for_room = false;
  ReceiverOptions receiver;        ///< its has_room is the loop's own
  GroupDecider decide;             ///< empty: groups are journaled, no decisions made
  DecisionCallback on_decision;
  /// Memory bounds of the groups kept for decisions: processed scans kept per group (beyond,
  /// a scan counts as failed, "not kept"), and groups open at once (beyond, the oldest open one
  /// is dropped; its end gives an error line, and replaying the journal decides it).
  std::size_t max_group_scans = 1024;
  std::size_t max_open_groups = 64;
  /// Set for multi-step decisions: a worker that finished a scan of a group computes its D_f
  /// to the group's scans finished before it, so the decision finds the pairs ready.
  MemberDistance member_distance;
};

class SessionLoop {
 public:
  SessionLoop(Journal& journal, Link& link, ScanProcessor process, ResultCallback on_result = {},
              SessionLoopOptions options = {});
  /// Stops the workers after the scan each is processing; queued scans stay in the journal
  /// (replayable) and are not processed.
  ~SessionLoop();
  SessionLoop(const SessionLoop&) = delete;
  SessionLoop& operator=(const SessionLoop&) = delete;

  /// One I/O step, never blocking: receive and answer frames, journal and queue completed
  /// scans, send finished results. A journal failure refuses that scan (storage_error()) and
  /// is not an error of the step.
  Status poll();
  /// Polls until `stop` is set.
  Status run(const std::atomic<bool>& stop);
  /// Polls until every stored scan has been processed and its result sent, at most
  /// timeout_ms; true when that happened.
  bool finish(int timeout_ms);

  /// Opens a group of the host's: scans stored from now on whose SCAN_BEGIN names no group
  /// belong to it (a group already open is ended first). Returns its id (kHostGroupBit set).
  Result<std::uint64_t> begin_group(std::string name = {});
  /// Ends a group — the host's, or a scanner's on the host's request: journals its end (a
  /// host group declares the scans it stored); its decisions follow when its stored scans
  /// are processed. A group already ended is ok.
  Status end_group(std::uint64_t group);
  /// Groups ended whose decisions are still to come, and decision lines delivered so far.
  std::size_t pending_groups() const;
  std::uint64_t decisions() const { return decisions_; }
  const ScanReceiver& receiver() const { return receiver_; }

  std::uint64_t stored() const { return receiver_.stored(); }
  std::uint64_t processed() const;
  std::uint64_t refused_busy() const { return receiver_.refused_busy(); }
  /// Why the journal last refused a scan (ok while it never did).
  const Status& storage_error() const { return receiver_.storage_error(); }
  /// The most scans that were ever waiting in the queue at once (≤ queue_capacity).
  std::size_t peak_queue() const;

 private:
  struct Done {
    std::uint64_t scan_id = 0, group = 0;
    ProcessedScan out;
    std::vector<std::pair<std::uint64_t, double>> distances;  ///< to earlier scans of its group
  };
  /// A group between its first stored scan and its decision (I/O thread only).
  struct OpenGroup {
    std::vector<std::uint64_t> waiting;  ///< stored, result not in yet
    SessionGroup group;                  ///< members and failures so far, then the end
    bool ended = false;
    std::uint32_t stored = 0;            ///< scans this session stored in it
    std::string host_name;               ///< a host group's name until it ends
    std::uint64_t opened = 0;            ///< order of opening (the oldest is dropped first)
    std::map<std::pair<std::uint64_t, std::uint64_t>, double> distances;  ///< (lower id, higher id) → D_f
  };
  std::vector<std::pair<std::uint64_t, double>> distances_to_group(std::uint64_t group, std::uint64_t scan_id, const GroupMember& member);
  OpenGroup& group(std::uint64_t id);
  void work();
  bool has_room();
  void queue_scan(const JournalRecord& scan);
  void group_ended(const JournalGroupEnd& end);
  void decide_ready();

  Link& link_;
  ScanProcessor process_;
  ResultCallback on_result_;
  SessionLoopOptions options_;
  ScanReceiver receiver_;

  mutable std::mutex mutex_;
  std::condition_variable wake_;  ///< a scan was queued, or stopping
  std::condition_variable room_;  ///< a worker took a scan from the queue, or stopping
  std::deque<JournalRecord> queue_;
  std::deque<Done> done_;
  /// Multi-step: each group's finished members, for the workers' distances (under mutex_).
  std::map<std::uint64_t, std::vector<std::pair<std::uint64_t, std::shared_ptr<const GroupMember>>>> finished_members_;
  Journal& journal_;
  std::map<std::uint64_t, OpenGroup> groups_;
  std::deque<std::uint64_t> dropped_;  ///< groups dropped from memory (the latest 1024)
  std::uint64_t opened_ = 0;
  std::uint64_t host_group_ = 0, next_host_group_ = kHostGroupBit | 1, decisions_ = 0;
  std::size_t busy_workers_ = 0, peak_queue_ = 0;
  std::uint64_t processed_ = 0;
  bool stopping_ = false;
  std::vector<std::thread> workers_;
};

}  // namespace turnstyle::bridge
