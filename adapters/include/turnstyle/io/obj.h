// Wavefront OBJ: `v` and `f` records (v, v/t, v//n, v/t/n, negative indices, polygons fanned);
// everything else is skipped and counted in the warnings.
#pragma once

#include <span>
#include <vector>

#include "turnstyle/io/format.h"

namespace turnstyle::io {

Result<ImportedMesh> read_obj(std::span<const std::uint8_t> bytes, const ReadOptions& options = {});
Result<std::vector<std::uint8_t>> encode_obj(const Mesh& mesh);

}  // namespace turnstyle::io
