// Mesh file formats, format detection, and the options and report every reader shares.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "turnstyle/base/limits.h"
#include "turnstyle/mesh/mesh.h"

namespace turnstyle::io {

enum class MeshFormat { kUnknown, kGlb, kGltf, kDraco, kPly, kObj, kStl, kOff };

/// "glb", "gltf", "drc", "ply", "obj", "stl", "off" or "unknown".
const char* format_name(MeshFormat format) noexcept;

/// From a file name's extension (case-insensitive); kUnknown when none matches.
MeshFormat format_from_extension(std::string_view path) noexcept;

/// From the content: magic bytes first (glTF, DRACO, ply, OFF, JSON, binary-STL size rule),
/// then text heuristics (solid/facet, OBJ keywords); `name_hint`'s extension breaks ties.
MeshFormat detect_format(std::span<const std::uint8_t> bytes, std::string_view name_hint = {}) noexcept;

/// How a Draco bitstream is decoded. Debian's libdraco can allocate without bound on hostile
/// input, so by default the decode runs in a forked worker under RLIMIT_AS and a deadline.
enum class DracoIsolation { kWorkerProcess, kInProcess };

class DracoWorker;  // draco.h

struct ReadOptions {
  Limits limits;
  DracoIsolation draco_isolation = DracoIsolation::kWorkerProcess;
  /// With kWorkerProcess: a decoder process kept across decodes (draco.h), or nullptr for one
  /// forked per decode. Not owned; it must outlive the reads that use it.
  DracoWorker* draco_worker = nullptr;
};

/// What a reader found besides the mesh.
struct ImportReport {
  MeshFormat format = MeshFormat::kUnknown;
  std::int64_t source_points = 0;     ///< Draco points / STL corners / file vertices before welding
  std::int64_t meshes = 0;            ///< glTF meshes (instances) merged
  std::int64_t primitives = 0;        ///< glTF primitives merged
  std::int64_t polygons_triangulated = 0;  ///< faces with > 3 corners fanned, strips, fans
  std::vector<std::string> warnings;  ///< things skipped or tolerated
};

struct ImportedMesh {
  Mesh mesh;
  ImportReport report;
};

struct WriteOptions {
  bool draco = false;             ///< GLB: KHR_draco_mesh_compression
  int draco_position_bits = 16;   ///< quantization of positions (Draco and Draco-GLB)
  bool draco_edgebreaker = true;  ///< false: sequential connectivity
  bool ply_ascii = false;
};

}  // namespace turnstyle::io
