// Both ends of a scan transfer (PROTOCOL.md) as step-driven state machines over a Link:
// ScanSender is the scanner firmware's side (the simulator tests and the demo use), and
// ScanReceiver the host's, which journals each verified scan before acknowledging it.
#pragma once
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "turnstyle/base/limits.h"
#include "turnstyle/bridge/journal.h"
#include "turnstyle/bridge/link.h"
#include "turnstyle/bridge/protocol.h"

namespace turnstyle::bridge {

struct SenderOptions {
  std::size_t chunk_bytes = 16 * 1024;  ///< at most kMaxChunkBytes
  int timeout_steps = 6;                ///< resend an unanswered frame after this many polls
  int max_attempts = 400;               ///< sends of one frame before the scan is failed
  int ping_steps = 0;                   ///< while idle, PING the host every this many polls (0: never)
  /// The highest session protocol version offered in HELLO (1: a scanner without groups).
  std::uint16_t highest_version = kHighestSessionVersion;
};

enum class ScanOutcome { kPending, kStored, kFailed };

/// The scanner side: first HELLO (the session's protocol version is the highest both ends
/// speak), then the queued scans and group ends one after the other, each frame stop-and-wait
/// with resend on timeout, resuming from the host's offset after NACKs and reconnections. A
/// scan (a group end) is kStored only when the host ACKs its SCAN_END (GROUP_END) with state
/// "stored".
class ScanSender {
 public:
  explicit ScanSender(SenderOptions options = {});
  /// Queues a scan, in `group` when not 0 (sent as part of it only in protocol version 2).
  void enqueue(std::uint64_t scan_id, PayloadFormat format, std::vector<std::uint8_t> payload, std::uint64_t group = 0);
  /// Queues the end of `group` after the scans queued so far: a GROUP_END declaring how many
  /// scans were queued in it. Fails (group_outcome) when the host speaks version 1 only.
  void end_group(std::uint64_t group, std::string name = {});
  ScanOutcome group_outcome(std::uint64_t group) const;
  /// Why a group's end failed ("" while it did not).
  std::string group_failure(std::uint64_t group) const;
  /// The session protocol version agreed by HELLO (0 until then).
  std::uint16_t version() const { return version_; }
  /// Reads what arrived, reacts, and (re)sends; call once per step.
  void poll(Link& link);
  bool idle() const { return current_ >= queue_.size(); }
  ScanOutcome outcome(std::uint64_t scan_id) const;
  const std::map<std::uint64_t, std::string>& results() const { return results_; }
  std::string failure(std::uint64_t scan_id) const;
  /// PINGs sent while idle, and how many of the latest went unanswered in a row (the host or
  /// the link is gone when that grows).
  std::uint64_t pings() const { return pings_; }
  std::uint64_t unanswered_pings() const { return unanswered_pings_; }
  /// The message of the host's last ERROR frame ("" while none came).
  const std::string& host_error() const { return host_error_; }

 private:
  enum class Phase { kBegin, kChunks, kEnd };
  struct Scan {  // a scan, or a group's end (group_end: id is the group's)
    std::uint64_t id;
    PayloadFormat format;
    std::vector<std::uint8_t> payload;
    Digest digest;
    ScanOutcome outcome = ScanOutcome::kPending;
    std::string failure = {};
    std::uint64_t group = 0;
    bool group_end = false;
    std::string name = {};
    std::uint32_t declared_scans = 0;
  };
  const Scan* find(std::uint64_t id, bool group_end) const;
  bool negotiate(Link& link);
  void handle(const Frame& f);
  void start_frame(FrameType type, std::vector<std::uint8_t> payload);
  void send_next();
  void finish(ScanOutcome outcome, std::string why = {});

  SenderOptions options_;
  std::vector<Scan> queue_;
  std::size_t current_ = 0;
  Phase phase_ = Phase::kBegin;
  std::uint64_t offset_ = 0;
  std::uint32_t next_sequence_ = 1;
  std::optional<Frame> in_flight_;
  std::vector<std::uint8_t> in_flight_bytes_;
  int waited_ = 0, attempts_ = 0;
  bool link_down_ = false, need_send_ = true;
  bool storage_refused_ = false;  ///< the host's last answer to the frame in flight: NACK storage
  int idle_steps_ = 0;
  std::uint32_t ping_sequence_ = 0;
  std::uint64_t pings_ = 0, unanswered_pings_ = 0;
  std::string host_error_;
  FrameReader reader_;
  std::map<std::uint64_t, std::string> results_;
  std::uint16_t version_ = 0;  ///< 0 while HELLO is unanswered
  int hello_attempts_ = 0, hello_waited_ = 0;
  std::uint32_t hello_sequence_ = 0;
};

/// A scan the host has stored: handed to `on_scan`, whose return value (JSON) goes back to the
/// scanner in a RESULT frame (empty: none).
using ScanHandler = std::function<std::string(const JournalRecord& scan)>;
/// A group end the host has stored (journaled; once per group).
using GroupEndHandler = std::function<void(const JournalGroupEnd& end)>;

struct ReceiverOptions {
  Limits limits;
  std::size_t max_open_scans = 4;  ///< scans being received at once (the oldest abandoned beyond)
  /// Back-pressure: while this returns false, a new SCAN_BEGIN and every SCAN_END are NACKed
  /// busy (the sender waits and resends). It may block until there is room instead (for a
  /// sender that cannot resend). Empty: always room.
  std::function<bool()> has_room;
};

/// The host side: reassembles scans from frames, verifies size and SHA-256, appends each to
/// the journal (synced) before ACKing its SCAN_END, then calls the handler. A scan already in
/// the journal is acknowledged as stored at once, so resends after a crash are harmless.
class ScanReceiver {
 public:
  ScanReceiver(Journal& journal, ScanHandler on_scan, ReceiverOptions options = {}, GroupEndHandler on_group_end = {});
  /// Reads what arrived and answers; call once per step. A journal that cannot store a scan
  /// is not an error here: that scan is NACKed (storage) and storage_error() keeps the cause.
  Status poll(Link& link);
  std::uint64_t stored() const { return stored_; }
  std::uint64_t refused_busy() const { return refused_busy_; }
  /// Scans NACKed because the journal failed, and the last failure (ok while none).
  std::uint64_t refused_storage() const { return refused_storage_; }
  /// SCAN_BEGINs NACKed because their id is stored with another payload.
  std::uint64_t refused_id_in_use() const { return refused_id_in_use_; }
  const Status& storage_error() const { return storage_error_; }
  /// Sends a RESULT frame for a scan whose processing finished after its poll (the session
  /// loop's workers); the handler then returns "".
  void send_result(Link& link, std::uint64_t scan_id, std::string json);
  const FrameReader& reader() const { return reader_; }
  /// The session protocol version agreed with the scanner's HELLO (1 without one: a scanner of
  /// version 1 sends none). GROUP_END and grouped SCAN_BEGINs are accepted in any case.
  std::uint16_t version() const { return version_; }
  /// A group the host opened: scans stored while it is set (and whose SCAN_BEGIN names no
  /// group) belong to it; 0 closes it.
  void set_host_group(std::uint64_t group) { host_group_ = group; }
  std::uint64_t host_group() const { return host_group_; }
  /// Journals the end of a group and hands it to the handler; a repeat of a stored end (same
  /// name and count) is ok and not handed on again, a different one is kInvalidArgument.
  Status end_group(const JournalGroupEnd& end);

 private:
  struct Partial {
    ScanBegin begin;
    std::vector<std::uint8_t> data;
  };
  Status handle(const Frame& f, Link& link);
  void reply(Link& link, FrameType type, std::vector<std::uint8_t> payload);

  Journal& journal_;
  ScanHandler on_scan_;
  ReceiverOptions options_;
  GroupEndHandler on_group_end_;
  std::uint16_t version_ = 1;
  std::uint64_t host_group_ = 0;
  std::map<std::uint64_t, Partial> open_;
  FrameReader reader_;
  std::uint32_t next_sequence_ = 1;
  std::uint64_t stored_ = 0, refused_busy_ = 0, refused_storage_ = 0, refused_id_in_use_ = 0;
  Status storage_error_;
};

}  // namespace turnstyle::bridge
