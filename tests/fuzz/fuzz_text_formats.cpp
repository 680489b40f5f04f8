// libFuzzer target: the PLY, OBJ, STL and OFF readers (format from the content).
#include <cstddef>
#include <cstdint>

#include "turnstyle/io/mesh_io.h"
#include "turnstyle/io/obj.h"
#include "turnstyle/io/off.h"
#include "turnstyle/io/ply.h"
#include "turnstyle/io/stl.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> bytes(data, size);
  (void)turnstyle::io::read_ply(bytes);
  (void)turnstyle::io::read_obj(bytes);
  (void)turnstyle::io::read_stl(bytes);
  (void)turnstyle::io::read_off(bytes);
  return 0;
}
