// The host's session loop: the I/O thread receives and journals scans (ScanReceiver) while
// worker threads process the ones already stored, so processing one scan overlaps receiving
// the next. The queue between them is bounded; when it is full the receiver NACKs busy and the
// scanner waits (back-pressure). Results go back as RESULT frames and to the host's callback,
// both on the I/O thread. A wire playback cannot resend what was refused, so there the
// receiver waits for room instead (wait_for_room).
#pragma once
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "turnstyle/bridge/session.h"

namespace turnstyle::bridge {

/// Turns one stored scan into its JSON result; runs on a worker thread, concurrently with
/// other calls when workers > 1. An exception becomes an {"error": ...} result.
using ScanProcessor = std::function<std::string(const JournalRecord& scan)>;
/// Receives each result on the I/O thread, after its RESULT frame was sent.
using ResultCallback = std::function<void(std::uint64_t scan_id, const std::string& json)>;

struct SessionLoopOptions {
  std::size_t queue_capacity = 2;  ///< stored scans waiting for a worker (back-pressure beyond)
  unsigned workers = 1;            ///< processing threads (≥ 1)
  int idle_sleep_us = 200;         ///< run(): pause when a poll found nothing to do
  /// For a source that cannot resend (a wire playback: its scanner's packets are fixed): a
  /// completed scan waits on the I/O thread for a free queue slot instead of being NACKed busy.
  bool wait_for_room = false;
  ReceiverOptions receiver;        ///< its has_room is the loop's own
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

  std::uint64_t stored() const { return receiver_.stored(); }
  std::uint64_t processed() const;
  std::uint64_t refused_busy() const { return receiver_.refused_busy(); }
  /// Why the journal last refused a scan (ok while it never did).
  const Status& storage_error() const { return receiver_.storage_error(); }
  /// The most scans that were ever waiting in the queue at once (≤ queue_capacity).
  std::size_t peak_queue() const;

 private:
  void work();
  bool has_room();

  Link& link_;
  ScanProcessor process_;
  ResultCallback on_result_;
  SessionLoopOptions options_;
  ScanReceiver receiver_;

  mutable std::mutex mutex_;
  std::condition_variable wake_;  ///< a scan was queued, or stopping
  std::condition_variable room_;  ///< a worker took a scan from the queue, or stopping
  std::deque<JournalRecord> queue_;
  std::deque<std::pair<std::uint64_t, std::string>> done_;
  std::size_t busy_workers_ = 0, peak_queue_ = 0;
  std::uint64_t processed_ = 0;
  bool stopping_ = false;
  std::vector<std::thread> workers_;
};

}  // namespace turnstyle::bridge
