// libFuzzer target: the frame reassembler and every payload decoder. The input's first byte
// of each piece gives that piece's length, as USB transfers of arbitrary sizes would split
// the stream; every frame the reader returns is decoded by its type.
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "turnstyle/bridge/protocol.h"

using namespace turnstyle::bridge;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FrameReader reader;
  std::size_t at = 0;
  while (at < size) {
    const std::size_t piece = std::min<std::size_t>(size - at - 1, static_cast<std::size_t>(data[at]) * 37 + 1);
    ++at;
    if (!reader.push(std::span(data + at, piece)).ok()) reader.clear();
    at += piece;
    while (auto f = reader.next()) {
      const std::span<const std::uint8_t> p(f->payload);
      switch (f->type) {
        case FrameType::kHello: (void)decode_hello(p); break;
        case FrameType::kScanBegin: (void)decode_scan_begin(p); break;
        case FrameType::kScanChunk: (void)decode_scan_chunk(p); break;
        case FrameType::kScanEnd: (void)decode_scan_end(p); break;
        case FrameType::kAck: (void)decode_ack(p); break;
        case FrameType::kNack: (void)decode_nack(p); break;
        case FrameType::kResult: (void)decode_result(p); break;
        case FrameType::kError: (void)decode_error(p); break;
        case FrameType::kGroupEnd: {
          auto g = decode_group_end(p);
          if (g.ok() && (g->group == 0 || g->name.size() > 255)) std::abort();
          break;
        }
        default: break;
      }
      if (f->payload.size() > kMaxPayloadBytes) std::abort();
    }
    if (reader.buffered() > 2 * (kMaxPayloadBytes + kFrameHeaderBytes + kFrameTrailerBytes)) std::abort();
  }
  return 0;
}
