// The recording-file transport: every packet a link carried, in order, with its direction
// and time. RecordingLink captures a live link (USB or loopback) while passing everything
// through; PlaybackLink plays the scanner's side of a capture back to a host, so a session —
// faults, resends and all — can be re-run offline exactly as it arrived. (The scan journal is
// the recording of *what* arrived; this is the recording of *how*.)
#pragma once
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "turnstyle/base/limits.h"
#include "turnstyle/bridge/link.h"
#include "turnstyle/bridge/session_file.h"

namespace turnstyle::bridge {

/// Largest packet a wire recording holds (one USB IN transfer of the host).
inline constexpr std::size_t kMaxRecordedPacketBytes = 128 * 1024;

enum class WireDirection : std::uint8_t { kHostToDevice = 0, kDeviceToHost = 1 };

struct WirePacket {
  WireDirection direction = WireDirection::kDeviceToHost;
  std::uint64_t time_us = 0;  ///< since the recording started
  Packet bytes;
};

/// What reading a wire recording found: the intact packets in order, and a torn or damaged
/// tail (reading stops there; every packet before it is kept).
struct WireRecording {
  FileHeader header;             ///< format 1 (turnstyle 0.1) carried no creation time or creator
  std::size_t header_bytes = 0;  ///< where the packets start
  std::vector<WirePacket> packets;
  bool damaged_tail = false;
  std::string problem;
};

/// Parses a wire recording: the "TSWR" file header (session_file.h; format 2; format 1 was the
/// magic and u32 1 alone), then per packet: u8 direction, u64 time in µs, u32 length ≤
/// kMaxRecordedPacketBytes, the bytes, CRC-32C of the record.
Result<WireRecording> parse_wire_recording(std::span<const std::uint8_t> bytes);
Result<WireRecording> read_wire_recording(const std::filesystem::path& path, const Limits& limits = {});

/// The wire-recording format this build writes.
inline constexpr std::uint32_t kWireRecordingFormat = 2;

/// Passes send/receive through to `inner` and appends each packet to the file (written per
/// packet, not synced: a capture, not the journal).
class RecordingLink final : public Link {
 public:
  /// Creates the capture at `path`, held under LockedFile's lock. An existing non-empty file
  /// (a capture included: one capture is one session) is refused and left as it was.
  static Result<RecordingLink> open(Link& inner, const std::filesystem::path& path, std::string_view creator = {});
  RecordingLink(RecordingLink&& other) noexcept = default;
  RecordingLink& operator=(RecordingLink&&) = delete;
  RecordingLink(const RecordingLink&) = delete;
  Status send(std::span<const std::uint8_t> packet) override;
  Result<std::optional<Packet>> receive() override;
  std::uint64_t packets() const { return packets_; }

 private:
  RecordingLink(Link& inner, LockedFile file);
  Status write(WireDirection direction, std::span<const std::uint8_t> packet);
  Link* inner_;
  LockedFile file_;
  std::uint64_t start_us_, packets_ = 0;
};

/// The scanner's side of a recording as a Link: receive() yields the recorded device → host
/// packets in order, one per call; what the host sends is counted and dropped.
class PlaybackLink final : public Link {
 public:
  explicit PlaybackLink(WireRecording recording);
  Status send(std::span<const std::uint8_t> packet) override;
  Result<std::optional<Packet>> receive() override;
  bool finished() const { return next_ >= recording_.packets.size(); }
  std::uint64_t host_packets() const { return host_packets_; }

 private:
  WireRecording recording_;
  std::size_t next_ = 0;
  std::uint64_t host_packets_ = 0;
};

}  // namespace turnstyle::bridge
