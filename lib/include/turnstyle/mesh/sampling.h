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

/// The face table of one mesh (areas, their running sum, normals), built once for the many
/// samplings of a scan; sample() gives exactly sample_surface's points. Holds a reference to
/// the mesh, which must outlive it. Thread-safe after construction.
class SurfaceSampler {
 public:
  /// Error for an invalid mesh or one of zero area.
  static Result<SurfaceSampler> build(const Mesh& mesh);
  /// `count` samples (count ≥ 0) from the generator seeded with `seed`.
  SurfaceSamples sample(std::int64_t count, std::uint64_t seed) const;

 private:
  explicit SurfaceSampler(const Mesh& mesh) : mesh_(&mesh) {}
  std::size_t face_of(double pick) const;

  const Mesh* mesh_;
  Eigen::Matrix<double, Eigen::Dynamic, 3> normals_;
  std::vector<double> cumulative_;  // cumulative_[f]: the area of faces 0…f
  double total_ = 0.0;
  // One bucket per face, of equal widths: a pick in bucket k lies in the faces first_[k] …
  // first_[k + 1] (see face_of).
  double width_ = 0.0;
  std::vector<double> edge_;
  std::vector<std::size_t> first_;
};

/// `count` samples of the surface. Error for an invalid mesh or one of zero area.
Result<SurfaceSamples> sample_surface(const Mesh& mesh, std::int64_t count, std::uint64_t seed);

}  // namespace turnstyle
