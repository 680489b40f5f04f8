// libFuzzer target: KHR_draco_mesh_compression inside a GLB. The input's first byte picks
// how the extension is declared (bufferView index, POSITION id, slice offset and length);
// the rest is the Draco payload placed in the BIN chunk.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "turnstyle/io/gltf.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 2) return 0;
  const std::uint8_t mode = data[0];
  const std::vector<std::uint8_t> payload(data + 1, data + size);
  const int view = (mode & 1) ? 1 : 0;                   // 1 names a bufferView that does not exist
  const int position_id = (mode >> 1) & 3;               // Draco attribute unique id
  const std::size_t offset = (mode >> 3) & 1 ? 4 : 0;    // a slice starting inside the payload
  const std::size_t length = (mode >> 4) & 1 ? payload.size() + 8 : payload.size() - std::min(offset, payload.size());
  std::string json = R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],)"
                     R"("meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1,"extensions":)"
                     R"({"KHR_draco_mesh_compression":{"bufferView":)" + std::to_string(view) +
                     R"(,"attributes":{"POSITION":)" + std::to_string(position_id) + R"(}}}}]}],)"
                     R"("accessors":[{"componentType":5126,"count":3,"type":"VEC3"},{"componentType":5125,"count":3,"type":"SCALAR"}],)"
                     R"("bufferViews":[{"buffer":0,"byteOffset":)" + std::to_string(offset) + R"(,"byteLength":)" +
                     std::to_string(length) + R"(}],"buffers":[{"byteLength":)" + std::to_string(payload.size()) +
                     R"(}],"extensionsUsed":["KHR_draco_mesh_compression"]})";
  while (json.size() % 4) json.push_back(' ');
  std::vector<std::uint8_t> bin = payload;
  while (bin.size() % 4) bin.push_back(0);
  std::vector<std::uint8_t> glb;
  auto put32 = [&glb](std::uint32_t v) {
    for (int i = 0; i < 4; ++i) glb.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  };
  put32(0x46546C67);
  put32(2);
  put32(static_cast<std::uint32_t>(28 + json.size() + bin.size()));
  put32(static_cast<std::uint32_t>(json.size()));
  put32(0x4E4F534A);
  glb.insert(glb.end(), json.begin(), json.end());
  put32(static_cast<std::uint32_t>(bin.size()));
  put32(0x004E4942);
  glb.insert(glb.end(), bin.begin(), bin.end());
  turnstyle::io::ReadOptions options;
  options.limits.decode_timeout_ms = 4000;
  (void)turnstyle::io::read_gltf(glb, options);
  return 0;
}
