// Object File Format (OFF, COFF, NOFF, CNOFF headers; comments; polygons fanned), the format
// of most geometry-processing test meshes (CGAL's data set among them).
#pragma once

#include <span>
#include <vector>

#include "turnstyle/io/format.h"

namespace turnstyle::io {

Result<ImportedMesh> read_off(std::span<const std::uint8_t> bytes, const ReadOptions& options = {});
Result<std::vector<std::uint8_t>> encode_off(const Mesh& mesh);

}  // namespace turnstyle::io
