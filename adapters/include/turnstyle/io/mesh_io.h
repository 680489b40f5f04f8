// Reading and writing meshes in any supported format: from bytes (what the scanner link
// hands over) or from a path, with the format detected from the content.
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>
#include <vector>

#include "turnstyle/io/format.h"

namespace turnstyle::io {

/// Decodes `bytes`; kUnknown detects the format from the content. External glTF URIs are
/// refused (bytes have no folder).
Result<ImportedMesh> decode_mesh(std::span<const std::uint8_t> bytes, MeshFormat format = MeshFormat::kUnknown,
                                 const ReadOptions& options = {});

/// Reads a file (size checked against limits before reading); a .gltf may reference files in
/// its own folder only.
Result<ImportedMesh> read_mesh(const std::filesystem::path& path, const ReadOptions& options = {});

/// Encodes in `format` (GLB, Draco, PLY, OBJ, STL or OFF).
Result<std::vector<std::uint8_t>> encode_mesh(const Mesh& mesh, MeshFormat format, const WriteOptions& options = {});

/// Writes a file, format from the extension (".glb", ".drc", ".ply", ".obj", ".stl", ".off").
Status write_mesh(const Mesh& mesh, const std::filesystem::path& path, const WriteOptions& options = {});

/// Reads a whole file, refusing one larger than `max_bytes`.
Result<std::vector<std::uint8_t>> read_file_bytes(const std::filesystem::path& path, std::size_t max_bytes);

/// Writes bytes to a file (truncating).
Status write_file_bytes(const std::filesystem::path& path, std::span<const std::uint8_t> bytes);

}  // namespace turnstyle::io
