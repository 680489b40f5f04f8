// Pose and scale normalization: surface centroid, bounding sphere, area-weighted PCA frame.
#pragma once

#include <Eigen/Core>

#include "turnstyle/mesh/mesh.h"

namespace turnstyle {

/// Area-weighted centroid of the surface (∫x dA / A). Zero for a mesh of zero area.
Eigen::Vector3d surface_centroid(const Mesh& mesh);

struct Sphere {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  double radius = 0.0;
};

/// Minimal enclosing sphere of the referenced vertices (Welzl's algorithm, move-to-front,
/// expected O(n)). Deterministic: points are shuffled with a fixed seed.
Sphere bounding_sphere(const Mesh& mesh);

/// Area-weighted covariance of the surface: (1/A)∫(x − c)(x − c)ᵀ dA, exact per triangle.
Eigen::Matrix3d surface_covariance(const Mesh& mesh);

struct PcaFrame {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();    ///< surface centroid
  Eigen::Vector3d variances = Eigen::Vector3d::Zero();  ///< descending
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();  ///< columns, right-handed, matching
};

/// Principal axes of surface_covariance, sorted by decreasing variance.
PcaFrame pca_frame(const Mesh& mesh);

enum class ScaleMode { kUnitArea, kUnitRadius };

struct NormalizedMesh {
  Mesh mesh;
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();  ///< added before scaling
  double scale = 1.0;                                     ///< then multiplied
};

/// Moves the surface centroid to the origin and scales to unit area or to a unit
/// bounding-sphere radius. Error for a mesh of zero area.
Result<NormalizedMesh> normalize_mesh(const Mesh& mesh, ScaleMode mode);

}  // namespace turnstyle
