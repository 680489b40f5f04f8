// libFuzzer target: raw Draco bitstreams, decoded in the bounded worker process.
#include <cstddef>
#include <cstdint>

#include "turnstyle/io/draco.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  turnstyle::io::ReadOptions options;
  options.limits.decode_timeout_ms = 4000;
  (void)turnstyle::io::read_draco({data, size}, options);
  return 0;
}
