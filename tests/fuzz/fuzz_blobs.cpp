// libFuzzer target: the binary codecs of the core — a model file (TSMD), a feature blob (TSFB)
// a library's learned model (TSLM) and its signature index's space (TSSX) — and the library
// store's compact feature blob (TSFC, its histograms Rice-coded). Each ends in a CRC-32C, which random bytes would
// almost never match, so the input is taken as the body and its CRC appended: the fuzzer
// reaches the decoders' size and layout checks instead of stopping at the checksum.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "turnstyle/base/checksum.h"
#include "turnstyle/decide/model.h"
#include "turnstyle/io/compact_features.h"
#include "turnstyle/shape/feature_blob.h"
#include "turnstyle/store/library_model.h"
#include "turnstyle/store/signature.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::vector<std::uint8_t> bytes(data, data + size);
  const std::uint32_t crc = turnstyle::crc32c(bytes);
  for (int i = 0; i < 4; ++i) bytes.push_back(static_cast<std::uint8_t>(crc >> (8 * i)));
  (void)turnstyle::deserialize_model(bytes);
  (void)turnstyle::deserialize_features(bytes);
  (void)turnstyle::deserialize_library_model(bytes);
  (void)turnstyle::deserialize_signature_space(bytes);
  (void)turnstyle::io::decode_compact_features(bytes);
  return 0;
}
