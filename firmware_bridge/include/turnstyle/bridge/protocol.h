// The scanner wire protocol (firmware_bridge/PROTOCOL.md): frames, their payloads, and the
// bounds-checked, resynchronizing frame reader.
#pragma once
#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "turnstyle/base/status.h"

namespace turnstyle::bridge {

/// The frame format's version (the byte at offset 4 of every frame; the same in protocol
/// versions 1 and 2).
inline constexpr std::uint8_t kProtocolVersion = 1;
/// The session protocol versions this build speaks (negotiated by HELLO): 2 adds groups —
/// SCAN_BEGIN with a group id, GROUP_END.
inline constexpr std::uint16_t kLowestSessionVersion = 1, kHighestSessionVersion = 2;
inline constexpr std::size_t kFrameHeaderBytes = 16, kFrameTrailerBytes = 4;
inline constexpr std::size_t kMaxChunkBytes = 64 * 1024;
inline constexpr std::size_t kMaxPayloadBytes = kMaxChunkBytes + 64;

enum class FrameType : std::uint8_t { kHello = 1, kScanBegin, kScanChunk, kScanEnd, kAck, kNack, kResult, kError, kPing, kGroupEnd };
const char* frame_type_name(FrameType type);

struct Frame {
  FrameType type = FrameType::kPing;
  std::uint32_t sequence = 0;
  std::vector<std::uint8_t> payload;
};

/// Header, payload and CRC-32C. Error for a payload over kMaxPayloadBytes.
Result<std::vector<std::uint8_t>> encode_frame(const Frame& frame);

/// Reassembles frames from a byte stream split arbitrarily (USB transfers). Holds at most one
/// frame's worth of bytes plus one push; bad magic, oversized lengths and CRC mismatches drop
/// a byte and resynchronize on the next magic, counted in `dropped_bytes` / `bad_frames`.
class FrameReader {
 public:
  /// Appends bytes; error (and nothing kept) if they would exceed the bound.
  Status push(std::span<const std::uint8_t> bytes);
  /// The next complete, verified frame, or nullopt when more bytes are needed.
  std::optional<Frame> next();
  /// A transfer ended: bytes of a frame still incomplete are dropped (every frame travels in
  /// one transfer, so they belong to a damaged one). Without this a corrupted length field
  /// could hold the reader waiting for up to 64 KiB of later traffic.
  void end_transfer();
  std::size_t buffered() const { return buffer_.size() - start_; }
  std::uint64_t bad_frames() const { return bad_frames_; }
  std::uint64_t dropped_bytes() const { return dropped_bytes_; }
  void clear() { buffer_.clear(), start_ = 0; }

 private:
  std::vector<std::uint8_t> buffer_;
  std::size_t start_ = 0;
  std::uint64_t bad_frames_ = 0, dropped_bytes_ = 0;
};

enum class PayloadFormat : std::uint8_t { kAuto = 0, kGlb, kDraco, kPly, kObj, kStl, kOff };
using Digest = std::array<std::uint8_t, 32>;

struct ScanBegin {
  std::uint64_t scan_id = 0;
  PayloadFormat format = PayloadFormat::kAuto;
  std::uint64_t total_size = 0;
  Digest sha256{};
  std::uint64_t group = 0;  ///< version 2: the group the scan belongs to (0: none)
};
/// GROUP_END (version 2): the sender put `declared_scans` scans in `group` and there are no
/// more; `name` is the group's style (its set or patient), possibly empty.
struct GroupEnd {
  std::uint64_t group = 0;
  std::uint32_t declared_scans = 0;
  std::string name;  ///< at most 255 bytes
};
struct ScanChunk {
  std::uint64_t scan_id = 0, offset = 0;
  std::vector<std::uint8_t> data;
};
enum class NackReason : std::uint8_t { kGap = 1, kChecksum, kTooLarge, kUnknownScan, kBusy, kStorage, kIdInUse };
struct Ack {
  std::uint32_t sequence = 0;
  std::uint64_t scan_id = 0, next_offset = 0;
  bool stored = false;  ///< ACK state 1: the scan is journaled
};
struct Nack {
  std::uint32_t sequence = 0;
  std::uint64_t scan_id = 0, next_offset = 0;
  NackReason reason = NackReason::kGap;
};
struct Hello {
  std::uint16_t lowest = kProtocolVersion, highest = kProtocolVersion;
  std::uint32_t max_chunk = kMaxChunkBytes;
  std::string device;
};
struct ScanResult {
  std::uint64_t scan_id = 0;
  std::string json;
};
/// ERROR: a failure of the host that the scanner should show, beyond one frame's NACK (its
/// journal cannot store scans: disk full) — a turnstyle ErrorCode and a message.
struct ErrorReport {
  std::uint32_t code = 0;
  std::string message;
};
inline constexpr std::size_t kMaxErrorMessageBytes = 1024;

/// Version 1's form (no group; `v.group` must be 0) or version 2's (with the group).
std::vector<std::uint8_t> encode(const ScanBegin& v, std::uint16_t version = kHighestSessionVersion);
std::vector<std::uint8_t> encode(const GroupEnd& v);  ///< the name cut to 255 bytes
std::vector<std::uint8_t> encode(const ScanChunk& v);
std::vector<std::uint8_t> encode_scan_end(std::uint64_t scan_id);
std::vector<std::uint8_t> encode(const Ack& v);
std::vector<std::uint8_t> encode(const Nack& v);
std::vector<std::uint8_t> encode(const Hello& v);
std::vector<std::uint8_t> encode(const ScanResult& v);
std::vector<std::uint8_t> encode(const ErrorReport& v);  ///< the message cut to kMaxErrorMessageBytes
/// Either version's form (by its length).
Result<ScanBegin> decode_scan_begin(std::span<const std::uint8_t> payload);
Result<GroupEnd> decode_group_end(std::span<const std::uint8_t> payload);
Result<ScanChunk> decode_scan_chunk(std::span<const std::uint8_t> payload);
Result<std::uint64_t> decode_scan_end(std::span<const std::uint8_t> payload);
Result<Ack> decode_ack(std::span<const std::uint8_t> payload);
Result<Nack> decode_nack(std::span<const std::uint8_t> payload);
Result<Hello> decode_hello(std::span<const std::uint8_t> payload);
Result<ScanResult> decode_result(std::span<const std::uint8_t> payload);
Result<ErrorReport> decode_error(std::span<const std::uint8_t> payload);

}  // namespace turnstyle::bridge
