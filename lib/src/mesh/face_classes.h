// Internal: per-face classification shared by validate_mesh and repair_mesh, so both apply
// the same rules (range, degeneracy, duplicates).
#pragma once

#include <cstdint>
#include <vector>

#include "turnstyle/mesh/mesh.h"

namespace turnstyle::detail {

enum class FaceClass : std::uint8_t {
  kValid = 0,
  kOutOfRange,      ///< an index < 0 or >= #V
  kRepeatedIndex,   ///< two corners are the same vertex
  kZeroArea,        ///< distinct indices but collinear (relative rule of validate.h)
  kNonFinite,       ///< touches a vertex with a NaN / Inf coordinate
  kDuplicate,       ///< same vertex set as an earlier valid face
};

/// Classifies every face; a face gets the first class that applies in the order above.
std::vector<FaceClass> classify_faces(const Mesh& mesh);

}  // namespace turnstyle::detail
