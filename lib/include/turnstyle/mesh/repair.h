// repair_mesh: explicit, reported repair of the problems validate_mesh finds.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "turnstyle/mesh/mesh.h"

namespace turnstyle {

struct RepairOptions {
  bool drop_invalid_faces = true;        ///< out-of-range indices or a non-finite vertex
  bool drop_degenerate_faces = true;     ///< validate.h's rule
  bool drop_duplicate_faces = true;      ///< same vertex set
  /// Weld vertices closer than this (absolute units); < 0 disables, 0 welds exact copies.
  /// Scanners and UV seams split vertices; welding restores the topology.
  double weld_tolerance = 0.0;
  bool orient_consistently = true;       ///< BFS over manifold edges, per component
  bool keep_largest_component = false;   ///< by face count
  /// Otherwise, scan debris: drop the components whose surface area is below this fraction of
  /// the largest component's (0: none by area) and, if `drop_detached_components`, those whose
  /// bounding box does not meet the largest one's grown by 5 % of its diagonal. The parts of a
  /// multi-part model (a CAD piece's separate head or cross) stay.
  double min_component_area = 0.0;
  bool drop_detached_components = false;
  bool drop_unreferenced_vertices = true;
};

struct RepairReport {
  std::int64_t invalid_faces_dropped = 0;
  std::int64_t vertices_welded = 0;       ///< vertices merged into another
  std::int64_t degenerate_faces_dropped = 0;
  std::int64_t duplicate_faces_dropped = 0;
  std::int64_t faces_flipped = 0;
  std::int64_t non_orientable_components = 0;  ///< left as they are
  std::int64_t components_dropped = 0;
  std::int64_t faces_in_dropped_components = 0;
  std::int64_t unreferenced_vertices_dropped = 0;
  /// One line per action taken, e.g. "welded 12 vertices (tolerance 1e-06)".
  std::vector<std::string> actions() const;
};

struct RepairedMesh {
  Mesh mesh;
  RepairReport report;
  /// For every input vertex, its index in `mesh`, or -1 when it was dropped.
  std::vector<std::int32_t> vertex_map;
};

/// Applies the enabled repairs in the order listed in RepairOptions. Error when nothing is
/// left (every face invalid or degenerate).
Result<RepairedMesh> repair_mesh(const Mesh& mesh, const RepairOptions& options = {});

}  // namespace turnstyle
