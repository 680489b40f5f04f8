// Uniform area-weighted surface sampling (thesis §3.2; Osada et al. 2002): a triangle is
// picked with probability proportional to its area, then the point
// (1 − √r1)·A + √r1(1 − r2)·B + √r1·r2·C. Seeded and deterministic.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "turnstyle/mesh/mesh.h"

namespace turnstyle {

struct SurfaceSamples {
  Eigen::Matrix<double, Eigen::Dynamic, 3> positions;  ///< #S by 3
  Eigen::Matrix<double, Eigen::Dynamic, 3> normals;    ///< #S by 3, the face normal
  std::vector<std::int32_t> faces;                     ///< face of each sample
};

/// `count` samples of the surface. Error for an invalid mesh or one of zero area.
Result<SurfaceSamples> sample_surface(const Mesh& mesh, std::int64_t count, std::uint64_t seed);

}  // namespace turnstyle
