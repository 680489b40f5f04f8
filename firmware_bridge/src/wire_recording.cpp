#include "turnstyle/bridge/wire_recording.h"

#include <sys/stat.h>

#include <chrono>
#include <utility>

#include "turnstyle/base/bytes.h"
#include "turnstyle/base/checksum.h"
#include "turnstyle/io/mesh_io.h"

namespace turnstyle::bridge {
namespace {

constexpr std::size_t kRecordOverhead = 1 + 8 + 4 + 4;

std::uint64_t now_us() {
  return static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now().time_since_epoch()).count());
}

}  // namespace

Result<WireRecording> parse_wire_recording(std::span<const std::uint8_t> bytes) {
  ByteReader start(bytes, "wire recording");
  if (!start.magic("TSWR").ok()) return Status(ErrorCode::kParseError, "not a wire recording (no TSWR header)");
  TS_ASSIGN_OR_RETURN(const std::uint32_t format, start.u32("format"));
  WireRecording out;
  if (format == 1) {
    out.header.format = 1;
    out.header_bytes = start.position();
  } else if (format == kWireRecordingFormat) {
    auto header = parse_file_header(bytes, "TSWR", out.header_bytes);
    if (!header.ok()) return Status(header.status().code(), "wire recording " + header.status().message());
    out.header = std::move(*header);
  } else {
    return Status(ErrorCode::kUnsupported, "wire recording: format " + std::to_string(format) + " (this build reads 1 and 2)");
  }
  std::size_t at = out.header_bytes;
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

RecordingLink::RecordingLink(Link& inner, LockedFile file) : inner_(&inner), file_(std::move(file)), start_us_(now_us()) {}

Result<RecordingLink> RecordingLink::open(Link& inner, const std::filesystem::path& path, std::string_view creator) {
  TS_ASSIGN_OR_RETURN(LockedFile file, LockedFile::open(path, "wire recording"));
  struct stat st {};
  if (::fstat(file.fd(), &st) != 0 || st.st_size != 0) {
    return Status(ErrorCode::kIoError, "wire recording '" + path.string() + "' already exists (" + std::to_string(st.st_size) +
                                           " bytes): a capture never writes over a file; left as it is, choose a new name");
  }
  TS_RETURN_IF_ERROR(file.write_all(encode_file_header("TSWR", new_file_header(kWireRecordingFormat, creator))));
  return RecordingLink(inner, std::move(file));
}

Status RecordingLink::write(WireDirection direction, std::span<const std::uint8_t> packet) {
  if (packet.size() > kMaxRecordedPacketBytes) return Status(ErrorCode::kLimitExceeded, "wire recording: packet over 128 KiB");
  ByteWriter w;
  w.u8(static_cast<std::uint8_t>(direction));
  w.u64(now_us() - start_us_);
  w.u32(static_cast<std::uint32_t>(packet.size()));
  w.raw(packet);
  w.crc();
  TS_RETURN_IF_ERROR(file_.write_all(w.bytes()));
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
