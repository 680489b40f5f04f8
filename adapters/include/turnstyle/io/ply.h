// Stanford PLY: ASCII and binary (either byte order) reading of the vertex x, y, z and face
// vertex_indices / vertex_index properties (other elements and properties are skipped);
// binary little-endian or ASCII writing.
#pragma once

#include <span>
#include <vector>

#include "turnstyle/io/format.h"

namespace turnstyle::io {

Result<ImportedMesh> read_ply(std::span<const std::uint8_t> bytes, const ReadOptions& options = {});
Result<std::vector<std::uint8_t>> encode_ply(const Mesh& mesh, const WriteOptions& options = {});

}  // namespace turnstyle::io
