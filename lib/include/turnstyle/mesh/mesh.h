// Mesh: the triangle mesh every stage works on, and the small geometric queries on it.
#pragma once

#include <cstdint>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "turnstyle/base/limits.h"
#include "turnstyle/base/status.h"

namespace turnstyle {

/// #V by 3 vertex positions (double precision, any units).
using Positions = Eigen::Matrix<double, Eigen::Dynamic, 3>;
/// #F by 3 vertex indices into Positions, counter-clockwise seen from outside.
using Triangles = Eigen::Matrix<std::int32_t, Eigen::Dynamic, 3>;

struct Mesh {
  Positions positions;
  Triangles triangles;

  Eigen::Index num_vertices() const { return positions.rows(); }
  Eigen::Index num_faces() const { return triangles.rows(); }
  bool empty() const { return positions.rows() == 0 || triangles.rows() == 0; }
};

struct BoundingBox {
  Eigen::Vector3d min = Eigen::Vector3d::Zero();
  Eigen::Vector3d max = Eigen::Vector3d::Zero();
  double diagonal() const { return (max - min).norm(); }
};

/// Axis-aligned bounds of the finite positions (all of them, referenced or not).
BoundingBox bounding_box(const Mesh& mesh);

/// #F areas; a face with an index out of range gets area 0.
Eigen::VectorXd face_areas(const Mesh& mesh);

/// #F unit normals (zero for degenerate faces).
Eigen::Matrix<double, Eigen::Dynamic, 3> face_normals(const Mesh& mesh);

/// Sum of face areas.
double surface_area(const Mesh& mesh);

/// Structural check before any geometry stage: non-empty, sizes within `limits`,
/// every index in range and every coordinate finite. Error names the first offender.
Status check_mesh(const Mesh& mesh, const Limits& limits = {});

/// Concatenates meshes (indices offset), e.g. for merging glTF primitives.
Mesh concatenate(const Mesh& a, const Mesh& b);

}  // namespace turnstyle
