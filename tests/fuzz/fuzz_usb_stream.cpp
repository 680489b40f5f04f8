// libFuzzer target: the host's receive path as the USB transport hands it over. The input,
// through FuzzedDataProvider, becomes a byte stream of frames — whole scans with their true
// digests (chunks resent, skipped or reordered), frames of fuzzed fields, raw garbage — cut
// into URB-sized transfers, each completing with a fuzzed status (completed, short,
// zero-length, stall, overflow, timeout, unplug), and is fed to ScanReceiver over a Link.
// Checks: the journal only ever holds payloads that some whole scan with that id carried
// (never a partial or corrupted one), and the reassembler stays bounded.
#include <unistd.h>

#include <cstdlib>
#include <deque>
#include <filesystem>
#include <map>
#include <set>
#include <variant>

#include <fuzzer/FuzzedDataProvider.h>

#include "turnstyle/base/checksum.h"
#include "turnstyle/bridge/journal.h"
#include "turnstyle/bridge/session.h"

using namespace turnstyle;
using namespace turnstyle::bridge;

namespace {

/// Transfers as UsbLink would deliver them: a packet, or the error of a failed transfer.
class TransferLink final : public Link {
 public:
  std::deque<std::variant<Packet, Status>> pending;
  std::size_t replies = 0;
  Status send(std::span<const std::uint8_t>) override {
    ++replies;
    return Status();
  }
  Result<std::optional<Packet>> receive() override {
    if (pending.empty()) return std::optional<Packet>();
    auto next = std::move(pending.front());
    pending.pop_front();
    if (auto* s = std::get_if<Status>(&next)) return *s;
    return std::optional<Packet>(std::move(std::get<Packet>(next)));
  }
};

void append_frame(std::vector<std::uint8_t>& stream, FrameType type, std::uint32_t sequence, std::vector<std::uint8_t> payload) {
  auto bytes = encode_frame(Frame{type, sequence, std::move(payload)});
  if (bytes.ok()) stream.insert(stream.end(), bytes->begin(), bytes->end());
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider in(data, size);
  std::vector<std::uint8_t> stream;
  std::multimap<std::uint64_t, std::vector<std::uint8_t>> whole;  // what complete scans carried
  std::uint32_t sequence = 1;
  for (int op = 0; op < 64 && in.remaining_bytes() > 0; ++op) {
    switch (in.ConsumeIntegralInRange<int>(0, 3)) {
      case 0: {  // a whole scan, chunked, with the true digest
        const std::uint64_t id = in.ConsumeIntegralInRange<std::uint64_t>(0, 7);
        const std::vector<std::uint8_t> payload = in.ConsumeBytes<std::uint8_t>(in.ConsumeIntegralInRange<std::size_t>(0, 3000));
        whole.emplace(id, payload);
        append_frame(stream, FrameType::kScanBegin, sequence++, encode(ScanBegin{id, PayloadFormat::kGlb, payload.size(), sha256(payload)}));
        std::size_t offset = 0;
        while (offset < payload.size() && in.remaining_bytes() > 0) {
          const std::size_t n = std::min(payload.size() - offset, in.ConsumeIntegralInRange<std::size_t>(1, 1024));
          const std::size_t at = in.ConsumeBool() ? offset : in.ConsumeIntegralInRange<std::size_t>(0, payload.size());
          const std::size_t end = std::min(payload.size(), at + n);
          append_frame(stream, FrameType::kScanChunk, sequence++,
                       encode(ScanChunk{id, at, std::vector<std::uint8_t>(payload.begin() + static_cast<std::ptrdiff_t>(at),
                                                                          payload.begin() + static_cast<std::ptrdiff_t>(end))}));
          if (at == offset) offset = end;
        }
        append_frame(stream, FrameType::kScanEnd, sequence++, encode_scan_end(id));
        break;
      }
      case 1: {  // a frame of fuzzed type and payload (valid CRC)
        const auto type = static_cast<FrameType>(in.ConsumeIntegralInRange<int>(1, 9));
        append_frame(stream, type, in.ConsumeIntegral<std::uint32_t>(), in.ConsumeBytes<std::uint8_t>(in.ConsumeIntegralInRange<std::size_t>(0, 200)));
        break;
      }
      case 2: {  // raw bytes (garbage, torn frames)
        const auto raw = in.ConsumeBytes<std::uint8_t>(in.ConsumeIntegralInRange<std::size_t>(0, 300));
        stream.insert(stream.end(), raw.begin(), raw.end());
        break;
      }
      default: {  // flip a byte of what is there so far
        if (!stream.empty()) stream[in.ConsumeIntegralInRange<std::size_t>(0, stream.size() - 1)] ^= in.ConsumeIntegralInRange<std::uint8_t>(1, 255);
        break;
      }
    }
  }
  // Cut into transfers, each with a status as libusb would report it.
  TransferLink link;
  std::size_t at = 0;
  while (at < stream.size()) {
    // Once the input is used up the provider answers the minimum: 4 KiB transfers then.
    const std::size_t want = in.remaining_bytes() > 0 ? in.ConsumeIntegralInRange<std::size_t>(1, 8192) : 4096;
    const std::size_t n = std::min(stream.size() - at, want);
    Packet p(stream.begin() + static_cast<std::ptrdiff_t>(at), stream.begin() + static_cast<std::ptrdiff_t>(at + n));
    at += n;
    switch (in.ConsumeIntegralInRange<int>(0, 7)) {
      case 0: p.resize(p.size() / 2); link.pending.emplace_back(std::move(p)); break;        // short
      case 1: break;                                                                        // zero-length: nothing
      case 2: link.pending.emplace_back(Status(ErrorCode::kDeviceError, "USB stall")); break;  // stall, data lost
      case 3: link.pending.emplace_back(Status(ErrorCode::kLimitExceeded, "USB overflow")); break;
      case 4: link.pending.emplace_back(Status(ErrorCode::kDeviceError, "USB unplugged")); break;
      default: link.pending.emplace_back(std::move(p)); break;                               // completed
    }
  }

  static const std::filesystem::path path =
      std::filesystem::temp_directory_path() / ("turnstyle_fuzz_usb_" + std::to_string(::getpid()) + ".journal");
  std::filesystem::remove(path);
  {
    auto journal = Journal::open(path);
    if (!journal.ok()) std::abort();
    ReceiverOptions options;
    options.limits.max_input_bytes = 1 << 20;
    ScanReceiver receiver(*journal, [](const JournalRecord&) { return std::string(); }, options);
    for (int polls = 0; !link.pending.empty() && polls < 100000; ++polls) {
      if (!receiver.poll(link).ok()) std::abort();  // the receiver reports journal failures through storage_error(), never here
      if (receiver.reader().buffered() > 2 * (kMaxPayloadBytes + kFrameHeaderBytes + kFrameTrailerBytes)) std::abort();
    }
  }
  auto stored = read_journal(path);
  if (!stored.ok() || !stored->problems.empty()) std::abort();
  std::set<std::uint64_t> ids;
  for (const JournalRecord& r : stored->records) {
    if (!ids.insert(r.scan_id).second) std::abort();  // stored twice
    bool carried = false;
    for (auto [it, end] = whole.equal_range(r.scan_id); it != end && !carried; ++it) carried = it->second == r.payload;
    if (!carried || sha256(r.payload) != r.sha256) std::abort();  // a payload no whole scan sent
  }
  std::filesystem::remove(path);
  return 0;
}
