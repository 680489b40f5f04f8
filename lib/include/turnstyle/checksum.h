// CRC-32C (Castagnoli), the checksum of every turnstyle file and frame format.
#pragma once

#include <cstdint>
#include <span>

namespace turnstyle {

/// CRC-32C of `bytes`, continuing from `crc` (0 to start). crc32c("123456789") = 0xE3069283.
std::uint32_t crc32c(std::span<const std::uint8_t> bytes, std::uint32_t crc = 0) noexcept;

}  // namespace turnstyle
