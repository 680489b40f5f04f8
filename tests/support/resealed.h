// Editing a checksummed file in a test (model, library model, feature blob: the content, then
// the CRC-32C of everything before it, little-endian), so that a reader gets past its checksum
// to the check under test.
#pragma once
#include <cstdint>
#include <utility>
#include <vector>

#include "turnstyle/base/checksum.h"

namespace turnstyle::test {

/// `bytes` with its trailing CRC-32C recomputed over what precedes it.
inline std::vector<std::uint8_t> resealed(std::vector<std::uint8_t> bytes) {
  bytes.resize(bytes.size() - 4);
  const std::uint32_t sum = crc32c(bytes);
  for (int i = 0; i < 4; ++i) bytes.push_back(static_cast<std::uint8_t>(sum >> (8 * i)));
  return bytes;
}

/// The same file claiming version `version` (the u32 after the four-byte magic), resealed.
inline std::vector<std::uint8_t> with_version(std::vector<std::uint8_t> bytes, std::uint8_t version) {
  bytes[4] = version;
  return resealed(std::move(bytes));
}

}  // namespace turnstyle::test
