#include "turnstyle/bridge/protocol.h"

#include <algorithm>

#include <cstring>

#include "turnstyle/base/checksum.h"

namespace turnstyle::bridge {
namespace {

constexpr std::uint8_t kMagic[4] = {'T', 'S', 'F', 'R'};

template <class T>
void put(std::vector<std::uint8_t>& out, T v) {
  for (std::size_t i = 0; i < sizeof(T); ++i) out.push_back(static_cast<std::uint8_t>(static_cast<std::uint64_t>(v) >> (8 * i)));
}

/// Bounds-checked little-endian reads of a payload.
class Cursor {
 public:
  explicit Cursor(std::span<const std::uint8_t> b, const char* what) : b_(b), what_(what) {}
  template <class T>
  bool get(T& v) {
    if (b_.size() - at_ < sizeof(T)) return false;
    std::uint64_t x = 0;
    for (std::size_t i = 0; i < sizeof(T); ++i) x |= static_cast<std::uint64_t>(b_[at_ + i]) << (8 * i);
    v = static_cast<T>(x);
    at_ += sizeof(T);
    return true;
  }
  bool bytes(std::uint8_t* out, std::size_t n) {
    if (b_.size() - at_ < n) return false;
    std::memcpy(out, b_.data() + at_, n);
    at_ += n;
    return true;
  }
  std::span<const std::uint8_t> rest() const { return b_.subspan(at_); }
  Status error() const { return Status(ErrorCode::kParseError, std::string(what_) + ": truncated payload"); }
  Status finish() const {
    return at_ == b_.size() ? Status() : Status(ErrorCode::kParseError, std::string(what_) + ": " + std::to_string(b_.size() - at_) + " extra bytes");
  }

 private:
  std::span<const std::uint8_t> b_;
  std::size_t at_ = 0;
  const char* what_;
};

}  // namespace

const char* frame_type_name(FrameType type) {
  switch (type) {
    case FrameType::kHello: return "HELLO";
    case FrameType::kScanBegin: return "SCAN_BEGIN";
    case FrameType::kScanChunk: return "SCAN_CHUNK";
    case FrameType::kScanEnd: return "SCAN_END";
    case FrameType::kAck: return "ACK";
    case FrameType::kNack: return "NACK";
    case FrameType::kResult: return "RESULT";
    case FrameType::kError: return "ERROR";
    case FrameType::kPing: return "PING";
    case FrameType::kGroupEnd: return "GROUP_END";
  }
  return "?";
}

Result<std::vector<std::uint8_t>> encode_frame(const Frame& f) {
  if (f.payload.size() > kMaxPayloadBytes) {
    return Status(ErrorCode::kLimitExceeded, "frame payload of " + std::to_string(f.payload.size()) + " bytes exceeds " + std::to_string(kMaxPayloadBytes));
  }
  std::vector<std::uint8_t> out(kMagic, kMagic + 4);
  out.reserve(kFrameHeaderBytes + f.payload.size() + kFrameTrailerBytes);
  put<std::uint8_t>(out, kProtocolVersion);
  put<std::uint8_t>(out, static_cast<std::uint8_t>(f.type));
  put<std::uint16_t>(out, 0);
  put<std::uint32_t>(out, f.sequence);
  put<std::uint32_t>(out, static_cast<std::uint32_t>(f.payload.size()));
  out.insert(out.end(), f.payload.begin(), f.payload.end());
  put<std::uint32_t>(out, crc32c(out));
  return out;
}

Status FrameReader::push(std::span<const std::uint8_t> bytes) {
  constexpr std::size_t kBound = 2 * (kFrameHeaderBytes + kMaxPayloadBytes + kFrameTrailerBytes);
  if (start_ > 0 && start_ == buffer_.size()) clear();
  if (start_ > kBound / 2) {
    buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(start_));
    start_ = 0;
  }
  if (buffered() + bytes.size() > kBound) {
    return Status(ErrorCode::kLimitExceeded, "frame reader: " + std::to_string(buffered() + bytes.size()) + " bytes pending exceed " + std::to_string(kBound));
  }
  buffer_.insert(buffer_.end(), bytes.begin(), bytes.end());
  return Status();
}

void FrameReader::end_transfer() {
  dropped_bytes_ += buffered();
  if (buffered() > 0) ++bad_frames_;
  clear();
}

std::optional<Frame> FrameReader::next() {
  while (buffered() >= kFrameHeaderBytes) {
    const std::uint8_t* p = buffer_.data() + start_;
    auto u32 = [&](std::size_t at) {
      return static_cast<std::uint32_t>(p[at]) | static_cast<std::uint32_t>(p[at + 1]) << 8 | static_cast<std::uint32_t>(p[at + 2]) << 16 |
             static_cast<std::uint32_t>(p[at + 3]) << 24;
    };
    const std::uint32_t length = u32(12);
    const bool header_ok = std::memcmp(p, kMagic, 4) == 0 && p[4] == kProtocolVersion && p[5] >= 1 && p[5] <= static_cast<std::uint8_t>(FrameType::kGroupEnd) && length <= kMaxPayloadBytes;
    if (!header_ok) {
      ++start_, ++dropped_bytes_;
      continue;
    }
    const std::size_t total = kFrameHeaderBytes + length + kFrameTrailerBytes;
    if (buffered() < total) return std::nullopt;
    if (crc32c(std::span(p, total - kFrameTrailerBytes)) != u32(total - kFrameTrailerBytes)) {
      ++bad_frames_, ++start_, ++dropped_bytes_;
      continue;
    }
    Frame f;
    f.type = static_cast<FrameType>(p[5]);
    f.sequence = u32(8);
    f.payload.assign(p + kFrameHeaderBytes, p + kFrameHeaderBytes + length);
    start_ += total;
    return f;
  }
  return std::nullopt;
}

std::vector<std::uint8_t> encode(const ScanBegin& v, std::uint16_t version) {
  std::vector<std::uint8_t> out;
  put(out, v.scan_id);
  put(out, static_cast<std::uint8_t>(v.format));
  put(out, v.total_size);
  out.insert(out.end(), v.sha256.begin(), v.sha256.end());
  if (version >= 2) put(out, v.group);
  return out;
}

std::vector<std::uint8_t> encode(const GroupEnd& v) {
  std::vector<std::uint8_t> out;
  put(out, v.group), put(out, v.declared_scans);
  const std::size_t n = std::min<std::size_t>(v.name.size(), 255);
  put<std::uint16_t>(out, static_cast<std::uint16_t>(n));
  out.insert(out.end(), v.name.begin(), v.name.begin() + static_cast<std::ptrdiff_t>(n));
  return out;
}

std::vector<std::uint8_t> encode(const ScanChunk& v) {
  std::vector<std::uint8_t> out;
  put(out, v.scan_id);
  put(out, v.offset);
  out.insert(out.end(), v.data.begin(), v.data.end());
  return out;
}

std::vector<std::uint8_t> encode_scan_end(std::uint64_t scan_id) {
  std::vector<std::uint8_t> out;
  put(out, scan_id);
  return out;
}

std::vector<std::uint8_t> encode(const Ack& v) {
  std::vector<std::uint8_t> out;
  put(out, v.sequence), put(out, v.scan_id), put(out, v.next_offset), put<std::uint8_t>(out, v.stored ? 1 : 0);
  return out;
}

std::vector<std::uint8_t> encode(const Nack& v) {
  std::vector<std::uint8_t> out;
  put(out, v.sequence), put(out, v.scan_id), put(out, v.next_offset), put(out, static_cast<std::uint8_t>(v.reason));
  return out;
}

std::vector<std::uint8_t> encode(const Hello& v) {
  std::vector<std::uint8_t> out;
  put(out, v.lowest), put(out, v.highest), put(out, v.max_chunk);
  const std::size_t n = std::min<std::size_t>(v.device.size(), 255);
  put<std::uint16_t>(out, static_cast<std::uint16_t>(n));
  out.insert(out.end(), v.device.begin(), v.device.begin() + static_cast<std::ptrdiff_t>(n));
  return out;
}

std::vector<std::uint8_t> encode(const ScanResult& v) {
  std::vector<std::uint8_t> out;
  put(out, v.scan_id);
  const std::size_t n = std::min(v.json.size(), kMaxPayloadBytes - 8);
  out.insert(out.end(), v.json.begin(), v.json.begin() + static_cast<std::ptrdiff_t>(n));
  return out;
}

std::vector<std::uint8_t> encode(const ErrorReport& v) {
  const std::size_t n = std::min(v.message.size(), kMaxErrorMessageBytes);
  std::vector<std::uint8_t> out(4 + n);
  for (int i = 0; i < 4; ++i) out[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(v.code >> (8 * i));
  std::copy_n(v.message.begin(), n, out.begin() + 4);
  return out;
}

Result<ScanBegin> decode_scan_begin(std::span<const std::uint8_t> payload) {
  Cursor c(payload, "SCAN_BEGIN");
  ScanBegin v;
  std::uint8_t format = 0;
  if (!c.get(v.scan_id) || !c.get(format) || !c.get(v.total_size) || !c.bytes(v.sha256.data(), 32)) return c.error();
  if (format > static_cast<std::uint8_t>(PayloadFormat::kOff)) return Status(ErrorCode::kParseError, "SCAN_BEGIN: unknown format " + std::to_string(format));
  v.format = static_cast<PayloadFormat>(format);
  if (!c.rest().empty() && !c.get(v.group)) return c.error();  // version 2's group id
  TS_RETURN_IF_ERROR(c.finish());
  return v;
}

Result<GroupEnd> decode_group_end(std::span<const std::uint8_t> payload) {
  Cursor c(payload, "GROUP_END");
  GroupEnd v;
  std::uint16_t n = 0;
  if (!c.get(v.group) || !c.get(v.declared_scans) || !c.get(n)) return c.error();
  if (n > 255 || c.rest().size() != n) return Status(ErrorCode::kParseError, "GROUP_END: bad name length");
  if (v.group == 0) return Status(ErrorCode::kParseError, "GROUP_END: group 0 is no group");
  v.name.assign(c.rest().begin(), c.rest().end());
  return v;
}

Result<ScanChunk> decode_scan_chunk(std::span<const std::uint8_t> payload) {
  Cursor c(payload, "SCAN_CHUNK");
  ScanChunk v;
  if (!c.get(v.scan_id) || !c.get(v.offset)) return c.error();
  const auto rest = c.rest();
  if (rest.size() > kMaxChunkBytes) return Status(ErrorCode::kParseError, "SCAN_CHUNK: chunk over 64 KiB");
  v.data.assign(rest.begin(), rest.end());
  return v;
}

Result<std::uint64_t> decode_scan_end(std::span<const std::uint8_t> payload) {
  Cursor c(payload, "SCAN_END");
  std::uint64_t id = 0;
  if (!c.get(id)) return c.error();
  TS_RETURN_IF_ERROR(c.finish());
  return id;
}

Result<Ack> decode_ack(std::span<const std::uint8_t> payload) {
  Cursor c(payload, "ACK");
  Ack v;
  std::uint8_t state = 0;
  if (!c.get(v.sequence) || !c.get(v.scan_id) || !c.get(v.next_offset) || !c.get(state)) return c.error();
  if (state > 1) return Status(ErrorCode::kParseError, "ACK: unknown state");
  v.stored = state == 1;
  TS_RETURN_IF_ERROR(c.finish());
  return v;
}

Result<Nack> decode_nack(std::span<const std::uint8_t> payload) {
  Cursor c(payload, "NACK");
  Nack v;
  std::uint8_t reason = 0;
  if (!c.get(v.sequence) || !c.get(v.scan_id) || !c.get(v.next_offset) || !c.get(reason)) return c.error();
  if (reason < 1 || reason > 7) return Status(ErrorCode::kParseError, "NACK: unknown reason");
  v.reason = static_cast<NackReason>(reason);
  TS_RETURN_IF_ERROR(c.finish());
  return v;
}

Result<Hello> decode_hello(std::span<const std::uint8_t> payload) {
  Cursor c(payload, "HELLO");
  Hello v;
  std::uint16_t n = 0;
  if (!c.get(v.lowest) || !c.get(v.highest) || !c.get(v.max_chunk) || !c.get(n)) return c.error();
  if (n > 255 || c.rest().size() != n) return Status(ErrorCode::kParseError, "HELLO: bad device name length");
  v.device.assign(c.rest().begin(), c.rest().end());
  return v;
}

Result<ErrorReport> decode_error(std::span<const std::uint8_t> payload) {
  Cursor c(payload, "ERROR");
  ErrorReport v;
  if (!c.get(v.code)) return c.error();
  if (c.rest().size() > kMaxErrorMessageBytes) return Status(ErrorCode::kParseError, "ERROR: message over 1 KiB");
  v.message.assign(c.rest().begin(), c.rest().end());
  return v;
}

Result<ScanResult> decode_result(std::span<const std::uint8_t> payload) {
  Cursor c(payload, "RESULT");
  ScanResult v;
  if (!c.get(v.scan_id)) return c.error();
  v.json.assign(c.rest().begin(), c.rest().end());
  return v;
}

}  // namespace turnstyle::bridge
