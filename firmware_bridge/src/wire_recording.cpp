#include "turnstyle/bridge/wire_recording.h"

#include <chrono>
#include <utility>

#include "turnstyle/bytes.h"
#include "turnstyle/checksum.h"
#include "turnstyle/io/mesh_io.h"

namespace turnstyle::bridge {
namespace {

constexpr std::uint32_t kVersion = 1;
constexpr std::size_t kRecordOverhead = 1 + 8 + 4 + 4;

std::uint64_t now_us() {
  return static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now().time_since_epoch()).count());
}

}  // namespace

Result<WireRecording> parse_wire_recording(std::span<const std::uint8_t> bytes) {
  ByteReader header(bytes, "wire recording");
  TS_RETURN_IF_ERROR(header.magic("TSWR"));
  TS_ASSIGN_OR_RETURN(const std::uint32_t version, header.u32("version"));
  if (version != kVersion) {
    return Status(ErrorCode::kUnsupported, "wire recording: version " + std::to_string(version) + " (this build reads 1)");
  }
  WireRecording out;
  std::size_t at = header.position();
  while (at < bytes.size()) {
    const auto rest = bytes.subspan(at);
    ByteReader r(rest, "wire recording packet at byte " + std::to_string(at));
    auto direction = r.u8("direction");
    auto time = r.u64("time");
    auto length = r.u32("length");
    Status problem;
    if (!direction.ok() || !time.ok() || !length.ok()) {
      problem = Status(ErrorCode::kParseError, "torn packet header at byte " + std::to_string(at));
    } else if (*direction > 1) {
      problem = Status(ErrorCode::kCorrupted, "bad direction at byte " + std::to_string(at));
    } else if (*length > kMaxRecordedPacketBytes) {
      problem = Status(ErrorCode::kCorrupted, "packet length " + std::to_string(*length) + " over the maximum at byte " + std::to_string(at));
    } else if (rest.size() < kRecordOverhead + *length) {
      problem = Status(ErrorCode::kParseError, "torn packet at byte " + std::to_string(at));
    } else {
      const auto record = rest.first(kRecordOverhead - 4 + *length);
      ByteReader tail(rest.subspan(record.size()), "crc");
      if (crc32c(record) != tail.u32("crc").value()) {
        problem = Status(ErrorCode::kCorrupted, "CRC mismatch in the packet at byte " + std::to_string(at));
      } else {
        out.packets.push_back({static_cast<WireDirection>(*direction), *time, Packet(record.begin() + 13, record.end())});
        at += kRecordOverhead + *length;
        continue;
      }
    }
    out.damaged_tail = true;
    out.problem = problem.message() + "; " + std::to_string(bytes.size() - at) + " bytes from there on not read";
    break;
  }
  return out;
}

Result<WireRecording> read_wire_recording(const std::filesystem::path& path, const Limits& limits) {
  TS_ASSIGN_OR_RETURN(std::vector<std::uint8_t> bytes, io::read_file_bytes(path, limits.max_input_bytes));
  auto r = parse_wire_recording(bytes);
  if (!r.ok()) return r.status().with_context(path.string());
  return r;
}

RecordingLink::RecordingLink(Link& inner, std::FILE* file) : inner_(&inner), file_(file), start_us_(now_us()) {}

RecordingLink::RecordingLink(RecordingLink&& o) noexcept
    : inner_(o.inner_), file_(std::exchange(o.file_, nullptr)), start_us_(o.start_us_), packets_(o.packets_) {}

RecordingLink::~RecordingLink() {
  if (file_) std::fclose(file_);
}

Result<RecordingLink> RecordingLink::open(Link& inner, const std::filesystem::path& path) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return Status(ErrorCode::kIoError, "wire recording '" + path.string() + "': cannot create it");
  ByteWriter w;
  w.magic("TSWR");
  w.u32(kVersion);
  if (std::fwrite(w.bytes().data(), 1, w.bytes().size(), f) != w.bytes().size() || std::fflush(f) != 0) {
    std::fclose(f);
    return Status(ErrorCode::kIoError, "wire recording '" + path.string() + "': cannot write it");
  }
  return RecordingLink(inner, f);
}

Status RecordingLink::write(WireDirection direction, std::span<const std::uint8_t> packet) {
  if (packet.size() > kMaxRecordedPacketBytes) return Status(ErrorCode::kLimitExceeded, "wire recording: packet over 128 KiB");
  ByteWriter w;
  w.u8(static_cast<std::uint8_t>(direction));
  w.u64(now_us() - start_us_);
  w.u32(static_cast<std::uint32_t>(packet.size()));
  w.raw(packet);
  w.crc();
  if (!file_ || std::fwrite(w.bytes().data(), 1, w.bytes().size(), file_) != w.bytes().size() || std::fflush(file_) != 0) {
    return Status(ErrorCode::kIoError, "wire recording: write failed");
  }
  ++packets_;
  return Status();
}

Status RecordingLink::send(std::span<const std::uint8_t> packet) {
  Status s = inner_->send(packet);
  if (s.ok()) TS_RETURN_IF_ERROR(write(WireDirection::kHostToDevice, packet));
  return s;
}

Result<std::optional<Packet>> RecordingLink::receive() {
  auto r = inner_->receive();
  if (r.ok() && r->has_value()) TS_RETURN_IF_ERROR(write(WireDirection::kDeviceToHost, **r));
  return r;
}

PlaybackLink::PlaybackLink(WireRecording recording) : recording_(std::move(recording)) {}

Status PlaybackLink::send(std::span<const std::uint8_t>) {
  ++host_packets_;
  return Status();
}

Result<std::optional<Packet>> PlaybackLink::receive() {
  while (next_ < recording_.packets.size()) {
    WirePacket& p = recording_.packets[next_++];
    if (p.direction == WireDirection::kDeviceToHost) return std::optional<Packet>(std::move(p.bytes));
  }
  return std::optional<Packet>();
}

}  // namespace turnstyle::bridge
