// Limits: one value that bounds every allocation an input can ask for. Checked before the
// allocation happens (a size field in a file or a frame is a claim, not a fact).
#pragma once

#include <cstddef>
#include <cstdint>

#include "turnstyle/base/status.h"

namespace turnstyle {

struct Limits {
  std::size_t max_input_bytes = std::size_t{1} << 30;      ///< one file or payload (1 GiB)
  std::size_t max_vertices = 20'000'000;                   ///< after decoding
  std::size_t max_faces = 40'000'000;                      ///< triangles after triangulation
  std::size_t max_eigenpairs = 4000;                       ///< spectral requests
  std::size_t max_frame_bytes = (std::size_t{64} << 10) + 64;  ///< one wire frame
  std::size_t max_decode_memory_bytes = std::size_t{2} << 30;  ///< hard cap for a Draco decode
  int decode_timeout_ms = 60'000;                          ///< wall-clock cap for a Draco decode
  std::size_t max_gltf_primitives = 65'536;                ///< primitives summed over all meshes
  std::size_t max_gltf_node_depth = 64;                    ///< scene graph recursion
};

/// Error if `value > limit`, with a message naming `what`, the value and the limit.
Status check_limit(const char* what, std::uint64_t value, std::uint64_t limit);

}  // namespace turnstyle
