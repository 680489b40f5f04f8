// Wire frames (firmware_bridge/PROTOCOL.md): round trips, and a reader that survives split,
// corrupted, truncated and oversized input without trusting a length field.
#include <doctest/doctest.h>

#include "turnstyle/base/checksum.h"
#include "turnstyle/base/random.h"
#include "turnstyle/bridge/protocol.h"

using namespace turnstyle;
using namespace turnstyle::bridge;

namespace {

std::vector<std::uint8_t> frame_bytes(FrameType type, std::uint32_t seq, std::vector<std::uint8_t> payload) {
  return encode_frame(Frame{type, seq, std::move(payload)}).value();
}

std::vector<std::uint8_t> random_bytes(Rng& rng, std::size_t n) {
  std::vector<std::uint8_t> b(n);
  for (auto& x : b) x = static_cast<std::uint8_t>(rng.below(256));
  return b;
}

}  // namespace

TEST_CASE("protocol: frames round-trip through the reader however the stream is split") {
  Rng rng(1);
  std::vector<Frame> sent;
  std::vector<std::uint8_t> stream;
  for (int i = 0; i < 40; ++i) {
    Frame f{static_cast<FrameType>(1 + rng.below(9)), static_cast<std::uint32_t>(rng.next_u64()), random_bytes(rng, rng.below(3000))};
    const auto bytes = encode_frame(f).value();
    stream.insert(stream.end(), bytes.begin(), bytes.end());
    sent.push_back(std::move(f));
  }
  for (std::size_t piece : {std::size_t{1}, std::size_t{7}, std::size_t{512}, std::size_t{65536}}) {
    FrameReader reader;
    std::vector<Frame> got;
    for (std::size_t at = 0; at < stream.size(); at += piece) {
      REQUIRE(reader.push(std::span(stream).subspan(at, std::min(piece, stream.size() - at))).ok());
      while (auto f = reader.next()) got.push_back(std::move(*f));
    }
    REQUIRE(got.size() == sent.size());
    for (std::size_t i = 0; i < got.size(); ++i) {
      CHECK(got[i].type == sent[i].type);
      CHECK(got[i].sequence == sent[i].sequence);
      CHECK(got[i].payload == sent[i].payload);
    }
    CHECK(reader.bad_frames() == 0);
  }
}

TEST_CASE("protocol: garbage, bit flips, truncation and oversized lengths are dropped and the reader resynchronizes") {
  Rng rng(2);
  const auto good = frame_bytes(FrameType::kScanChunk, 7, random_bytes(rng, 100));
  for (int trial = 0; trial < 300; ++trial) {
    std::vector<std::uint8_t> stream = random_bytes(rng, rng.below(200));  // leading garbage
    auto damaged = good;
    const int kind = trial % 3;
    if (kind == 0) damaged[rng.below(damaged.size())] ^= static_cast<std::uint8_t>(1u << rng.below(8));
    if (kind == 1) damaged.resize(rng.below(damaged.size()));
    if (kind == 2) {
      for (int k = 0; k < 4; ++k) damaged[12 + static_cast<std::size_t>(k)] = 0xFF;  // length 4 GiB
    }
    stream.insert(stream.end(), damaged.begin(), damaged.end());
    stream.insert(stream.end(), good.begin(), good.end());
    FrameReader reader;
    REQUIRE(reader.push(stream).ok());
    std::vector<Frame> got;
    while (auto f = reader.next()) got.push_back(std::move(*f));
    // A flipped length bit can make the reader wait for bytes of a frame that will fail its
    // CRC; later traffic (the sender's resends) completes it and the reader recovers.
    for (int resend = 0; got.empty() && resend < 1000; ++resend) {
      REQUIRE(reader.push(good).ok());
      while (auto f = reader.next()) got.push_back(std::move(*f));
    }
    // An intact frame always arrives; the damaged one never does as a different frame.
    REQUIRE_FALSE(got.empty());
    for (const Frame& f : got) {
      CHECK(f.sequence == 7);
      CHECK(f.payload == std::vector<std::uint8_t>(good.begin() + 16, good.end() - 4));
    }
  }
  // The reader's bound: a flood of bytes without a frame is refused, not stored.
  FrameReader reader;
  const std::vector<std::uint8_t> flood(300000, 0x54);
  CHECK(reader.push(flood).code() == ErrorCode::kLimitExceeded);
  CHECK(encode_frame(Frame{FrameType::kScanChunk, 1, std::vector<std::uint8_t>(kMaxPayloadBytes + 1)}).status().code() == ErrorCode::kLimitExceeded);
}

TEST_CASE("protocol: payloads round-trip and truncated or oversized payloads are refused") {
  const ScanBegin b{42, PayloadFormat::kGlb, 123456, sha256(std::vector<std::uint8_t>{1, 2, 3}), 77};
  auto b2 = decode_scan_begin(encode(b));
  REQUIRE(b2.ok());
  CHECK(b2->scan_id == 42);
  CHECK(b2->format == PayloadFormat::kGlb);
  CHECK(b2->total_size == 123456);
  CHECK(b2->sha256 == b.sha256);
  CHECK(b2->group == 77);
  // Version 1's form: 8 bytes shorter, no group; a version-1 host never sees the group id.
  const auto v1 = encode(ScanBegin{42, PayloadFormat::kGlb, 123456, b.sha256}, 1);
  CHECK(v1.size() + 8 == encode(b).size());
  REQUIRE(decode_scan_begin(v1).ok());
  CHECK(decode_scan_begin(v1)->group == 0);
  auto g2 = decode_group_end(encode(GroupEnd{9, 32, "set 7"}));
  REQUIRE(g2.ok());
  CHECK((g2->group == 9 && g2->declared_scans == 32 && g2->name == "set 7"));
  CHECK(encode(GroupEnd{9, 1, std::string(400, 'n')}).size() == 8 + 4 + 2 + 255);
  CHECK_FALSE(decode_group_end(encode(GroupEnd{0, 1, "x"})).ok());  // group 0 is no group
  const Ack a{9, 42, 65536, true};
  auto a2 = decode_ack(encode(a));
  REQUIRE(a2.ok());
  CHECK((a2->sequence == 9 && a2->scan_id == 42 && a2->next_offset == 65536 && a2->stored));
  auto n2 = decode_nack(encode(Nack{3, 42, 100, NackReason::kChecksum}));
  REQUIRE(n2.ok());
  CHECK(n2->reason == NackReason::kChecksum);
  auto c2 = decode_scan_chunk(encode(ScanChunk{42, 4096, {9, 8, 7}}));
  REQUIRE(c2.ok());
  CHECK(c2->data == std::vector<std::uint8_t>{9, 8, 7});
  auto h2 = decode_hello(encode(Hello{1, 1, 65536, "scanner-7"}));
  REQUIRE(h2.ok());
  CHECK(h2->device == "scanner-7");
  auto r2 = decode_result(encode(ScanResult{42, "{\"style\":\"a\"}"}));
  REQUIRE(r2.ok());
  CHECK(r2->json == "{\"style\":\"a\"}");
  auto e2 = decode_error(encode(ErrorReport{5, "journal: write: No space left on device"}));
  REQUIRE(e2.ok());
  CHECK((e2->code == 5 && e2->message == "journal: write: No space left on device"));
  CHECK(encode(ErrorReport{5, std::string(5000, 'x')}).size() == 4 + kMaxErrorMessageBytes);
  CHECK_FALSE(decode_error(std::vector<std::uint8_t>(4 + kMaxErrorMessageBytes + 1, 'x')).ok());
  for (std::uint8_t reason = 1; reason <= 7; ++reason) {
    auto n = encode(Nack{3, 42, 100, static_cast<NackReason>(reason)});
    CHECK(decode_nack(n).ok());
    n.back() = 0;
    CHECK_FALSE(decode_nack(n).ok());
    n.back() = 8;
    CHECK_FALSE(decode_nack(n).ok());
  }
  // Every truncation of every payload with a fixed part is an error under its own decoder,
  // never a value; and one byte more than a fixed-size payload is an error too.
  using Decoder = bool (*)(std::span<const std::uint8_t>);
  const std::vector<std::pair<std::vector<std::uint8_t>, Decoder>> payloads = {
      {v1, [](std::span<const std::uint8_t> s) { return decode_scan_begin(s).ok(); }},
      {encode(GroupEnd{9, 32, ""}), [](std::span<const std::uint8_t> s) { return decode_group_end(s).ok(); }},
      {encode(a), [](std::span<const std::uint8_t> s) { return decode_ack(s).ok(); }},
      {encode(Nack{3, 42, 100, NackReason::kGap}), [](std::span<const std::uint8_t> s) { return decode_nack(s).ok(); }},
      {encode(Nack{3, 42, 100, NackReason::kStorage}), [](std::span<const std::uint8_t> s) { return decode_nack(s).ok(); }},
      {encode_scan_end(5), [](std::span<const std::uint8_t> s) { return decode_scan_end(s).ok(); }},
      {encode(Hello{1, 1, 65536, "scanner-7"}), [](std::span<const std::uint8_t> s) { return decode_hello(s).ok(); }},
  };
  for (const auto& [p, decodes] : payloads) {
    CHECK(decodes(p));
    for (std::size_t cut = 0; cut < p.size(); ++cut) CHECK_FALSE(decodes(std::span(p).first(cut)));
    std::vector<std::uint8_t> longer = p;
    longer.push_back(0);
    CHECK_FALSE(decodes(longer));
  }
  // Version 2's SCAN_BEGIN: every cut is refused but the one at version 1's length.
  const auto v2 = encode(b);
  for (std::size_t cut = 0; cut < v2.size(); ++cut) CHECK(decode_scan_begin(std::span(v2).first(cut)).ok() == (cut == v1.size()));
  // Variable-size payloads: cut inside their fixed part, refused.
  const auto chunk = encode(ScanChunk{42, 4096, {9}}), result = encode(ScanResult{42, "{}"}), error = encode(ErrorReport{5, "m"});
  for (std::size_t cut = 0; cut < 16; ++cut) CHECK_FALSE(decode_scan_chunk(std::span(chunk).first(cut)).ok());
  for (std::size_t cut = 0; cut < 8; ++cut) CHECK_FALSE(decode_result(std::span(result).first(cut)).ok());
  for (std::size_t cut = 0; cut < 4; ++cut) CHECK_FALSE(decode_error(std::span(error).first(cut)).ok());
  std::vector<std::uint8_t> bad_format = encode(b);
  bad_format[8] = 99;
  CHECK(decode_scan_begin(bad_format).status().code() == ErrorCode::kParseError);
  CHECK_FALSE(decode_scan_chunk(std::vector<std::uint8_t>(16 + kMaxChunkBytes + 1)).ok());
}
