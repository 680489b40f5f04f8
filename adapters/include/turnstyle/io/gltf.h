// glTF 2.0 (.gltf JSON with data URIs or same-folder files, .glb) with
// KHR_draco_mesh_compression: reading every TRIANGLES primitive of the scene with node
// transforms applied, and writing GLB (optionally Draco-compressed, with debug overlays).
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "turnstyle/io/format.h"

namespace turnstyle::io {

/// Decodes .glb or .gltf bytes. External URIs are refused unless `base_folder` is given, and
/// then only plain file names inside that folder (no "..", no absolute path, no symlink out).
Result<ImportedMesh> read_gltf(std::span<const std::uint8_t> bytes, const ReadOptions& options = {},
                               const std::optional<std::filesystem::path>& base_folder = std::nullopt);

/// Extra content for a debug GLB: per-vertex colours (#V by 3, in [0,1]) and line segments
/// (e.g. a skeleton) drawn as a LINES primitive.
struct GlbOverlay {
  Eigen::Matrix<float, Eigen::Dynamic, 3> vertex_colors;   ///< empty or #V by 3
  Eigen::Matrix<double, Eigen::Dynamic, 3> line_points;    ///< #P by 3
  Eigen::Matrix<std::int32_t, Eigen::Dynamic, 2> line_segments;  ///< #S by 2 into line_points
};

/// One mesh in one node of one scene. Draco (options.draco) compresses positions and indices;
/// overlay colours and lines are stored uncompressed.
Result<std::vector<std::uint8_t>> encode_glb(const Mesh& mesh, const WriteOptions& options = {},
                                             const GlbOverlay& overlay = {});

}  // namespace turnstyle::io
