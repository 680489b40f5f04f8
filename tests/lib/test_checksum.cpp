// CRC-32C and SHA-256 against their published check values (RFC 3720 / FIPS 180-4 examples).
#include <cstdio>
#include <string>
#include <vector>

#include <doctest/doctest.h>

#include "turnstyle/base/checksum.h"
#include "turnstyle/base/random.h"

using namespace turnstyle;

namespace {

std::span<const std::uint8_t> bytes_of(const std::string& s) { return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()}; }

std::string hex(const std::array<std::uint8_t, 32>& d) {
  std::string out;
  char b[3];
  for (std::uint8_t x : d) std::snprintf(b, sizeof b, "%02x", x), out += b;
  return out;
}

}  // namespace

TEST_CASE("crc32c: the check value, incremental use, and sensitivity to every bit") {
  CHECK(crc32c(bytes_of("123456789")) == 0xE3069283u);
  CHECK(crc32c(bytes_of("")) == 0u);
  CHECK(crc32c(bytes_of("56789"), crc32c(bytes_of("1234"))) == 0xE3069283u);
  std::string s = "turnstyle frame payload";
  const std::uint32_t base = crc32c(bytes_of(s));
  for (std::size_t i = 0; i < s.size() * 8; ++i) {
    std::string flipped = s;
    flipped[i / 8] = static_cast<char>(flipped[i / 8] ^ (1 << (i % 8)));
    CHECK(crc32c(bytes_of(flipped)) != base);
  }
}

TEST_CASE("crc32c: the CPU's instructions and the tables agree on every length, alignment and continuation") {
  CHECK(crc32c_tables(bytes_of("123456789")) == 0xE3069283u);
  Rng rng(4);
  std::vector<std::uint8_t> data(300);
  for (std::uint8_t& b : data) b = static_cast<std::uint8_t>(rng.below(256));
  for (std::size_t offset = 0; offset < 9; ++offset) {
    for (std::size_t length = 0; offset + length <= data.size(); length += 7) {
      const std::span<const std::uint8_t> part(data.data() + offset, length);
      CHECK(crc32c(part) == crc32c_tables(part));
      CHECK(crc32c(part, 0x12345678u) == crc32c_tables(part, 0x12345678u));
    }
  }
}

TEST_CASE("hex_digest: lowercase hex digits, two per byte, in order") {
  const std::uint8_t bytes[] = {0x00, 0xff, 0x1a, 0xb0};
  CHECK(hex_digest(bytes) == "00ff1ab0");
  CHECK(hex_digest({}).empty());
  const auto d = sha256(bytes_of("abc"));
  CHECK(hex_digest(d) == hex(d));
}

TEST_CASE("sha256: FIPS 180-4 examples and incremental updates in random pieces") {
  CHECK(hex(sha256(bytes_of(""))) == "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  CHECK(hex(sha256(bytes_of("abc"))) == "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  CHECK(hex(sha256(bytes_of("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"))) ==
        "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  const std::string million(1000000, 'a');
  CHECK(hex(sha256(bytes_of(million))) == "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
  Rng rng(1);
  std::vector<std::uint8_t> data(5000);
  for (auto& b : data) b = static_cast<std::uint8_t>(rng.below(256));
  for (int trial = 0; trial < 20; ++trial) {
    Sha256 s;
    std::size_t at = 0;
    while (at < data.size()) {
      const std::size_t n = std::min<std::size_t>(data.size() - at, rng.below(130));
      s.update(std::span(data).subspan(at, n));
      at += n;
    }
    CHECK(s.finish() == sha256(data));
  }
}
