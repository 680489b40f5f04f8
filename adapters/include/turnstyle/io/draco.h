// Raw Draco (.drc) bitstreams: decoding (bounded, isolated) and encoding.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "turnstyle/io/format.h"

namespace turnstyle::io {

/// Triangles and positions as Draco stores them: one vertex per position attribute value
/// (so points that differ only in normals or UVs share a vertex).
struct DracoMesh {
  Mesh mesh;
  std::int64_t points = 0;  ///< Draco's point count (attribute-value combinations)
};

/// Decodes a Draco mesh. `position_attribute_id` selects the position attribute by unique id
/// (glTF's KHR_draco_mesh_compression); −1 takes the first POSITION attribute. A point
/// cloud, a decoder failure, a crash or an overrun of the memory or time bound of
/// `options` is an error value.
Result<DracoMesh> decode_draco(std::span<const std::uint8_t> bytes, const ReadOptions& options = {},
                               int position_attribute_id = -1);

/// decode_draco with the ImportReport of the other readers.
Result<ImportedMesh> read_draco(std::span<const std::uint8_t> bytes, const ReadOptions& options = {});

/// Encodes positions (quantized to options.draco_position_bits) and triangles.
Result<std::vector<std::uint8_t>> encode_draco(const Mesh& mesh, const WriteOptions& options = {});

/// The hard memory bound used for a Draco decode of `input_bytes` bytes:
/// min(limits.max_decode_memory_bytes, 96 MiB + 256 × input_bytes).
std::size_t draco_memory_bound(std::size_t input_bytes, const Limits& limits);

}  // namespace turnstyle::io
