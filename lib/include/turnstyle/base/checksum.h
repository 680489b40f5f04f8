// Checksums: CRC-32C (Castagnoli), the integrity check of every turnstyle file and frame
// format, and SHA-256 (FIPS 180-4), the end-to-end digest of a scan payload on the wire.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>

namespace turnstyle {

/// CRC-32C of `bytes`, continuing from `crc` (0 to start). crc32c("123456789") = 0xE3069283.
/// With the CPU's CRC instructions where it has them (x86-64 SSE 4.2, AArch64 CRC), chosen at
/// run time; else crc32c_tables.
std::uint32_t crc32c(std::span<const std::uint8_t> bytes, std::uint32_t crc = 0) noexcept;
/// The same from tables (slicing by 8), on any CPU.
std::uint32_t crc32c_tables(std::span<const std::uint8_t> bytes, std::uint32_t crc = 0) noexcept;

/// SHA-256 digest, incrementally: update() any number of times, then finish().
/// sha256("abc") = ba7816bf 8f01cfea 414140de 5dae2223 b00361a3 96177a9c b410ff61 f20015ad.
class Sha256 {
 public:
  Sha256();
  void update(std::span<const std::uint8_t> bytes) noexcept;
  std::array<std::uint8_t, 32> finish() noexcept;

 private:
  void block(const std::uint8_t* p) noexcept;
  std::array<std::uint32_t, 8> h_;
  std::array<std::uint8_t, 64> buffer_{};
  std::uint64_t length_ = 0;
  std::size_t used_ = 0;
};

/// One-shot SHA-256.
std::array<std::uint8_t, 32> sha256(std::span<const std::uint8_t> bytes) noexcept;

/// A digest as lowercase hex digits (64 for a SHA-256: what a library records of an input).
std::string hex_digest(std::span<const std::uint8_t> digest);

}  // namespace turnstyle
