// STL, ASCII and binary. STL stores every triangle's corners separately: the reader welds
// corners with bit-identical coordinates (source_points keeps the corner count).
#pragma once

#include <span>
#include <vector>

#include "turnstyle/io/format.h"

namespace turnstyle::io {

Result<ImportedMesh> read_stl(std::span<const std::uint8_t> bytes, const ReadOptions& options = {});
/// Binary STL with per-face normals.
Result<std::vector<std::uint8_t>> encode_stl(const Mesh& mesh);

}  // namespace turnstyle::io
