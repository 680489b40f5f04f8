// libFuzzer target: glTF JSON or GLB bytes through the bounded glTF reader.
#include <cstddef>
#include <cstdint>

#include "turnstyle/io/gltf.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  turnstyle::io::ReadOptions options;
  options.limits.decode_timeout_ms = 4000;
  (void)turnstyle::io::read_gltf({data, size}, options);
  return 0;
}
