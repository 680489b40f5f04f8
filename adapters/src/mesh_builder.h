// Internal: growing a mesh from a reader with Limits checked on every addition, and the
// polygon fan triangulation the text readers share.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "turnstyle/io/format.h"

namespace turnstyle::io::detail {

class MeshBuilder {
 public:
  explicit MeshBuilder(const Limits& limits) : limits_(limits) {}

  Status add_vertex(double x, double y, double z) {
    if (vertices_.size() >= limits_.max_vertices) {
      return Status(ErrorCode::kLimitExceeded,
                    "more than " + std::to_string(limits_.max_vertices) + " vertices (Limits::max_vertices)");
    }
    vertices_.push_back({x, y, z});
    return Status();
  }
  Status add_triangle(std::int64_t a, std::int64_t b, std::int64_t c) {
    if (triangles_.size() >= limits_.max_faces) {
      return Status(ErrorCode::kLimitExceeded,
                    "more than " + std::to_string(limits_.max_faces) + " triangles (Limits::max_faces)");
    }
    triangles_.push_back({static_cast<std::int32_t>(a), static_cast<std::int32_t>(b), static_cast<std::int32_t>(c)});
    return Status();
  }
  /// Fan-triangulates a polygon of vertex indices already checked to be in range.
  Status add_polygon(const std::vector<std::int64_t>& corners, std::int64_t& polygons_triangulated) {
    if (corners.size() < 3) {
      return Status(ErrorCode::kParseError, "a face with " + std::to_string(corners.size()) + " corners");
    }
    if (corners.size() > 3) ++polygons_triangulated;
    for (std::size_t i = 1; i + 1 < corners.size(); ++i) {
      TS_RETURN_IF_ERROR(add_triangle(corners[0], corners[i], corners[i + 1]));
    }
    return Status();
  }
  std::size_t num_vertices() const { return vertices_.size(); }
  std::size_t num_triangles() const { return triangles_.size(); }
  void reserve(std::size_t vertices, std::size_t triangles) {
    vertices_.reserve(std::min(vertices, limits_.max_vertices));
    triangles_.reserve(std::min(triangles, limits_.max_faces));
  }

  Mesh build() const {
    Mesh m;
    m.positions.resize(static_cast<Eigen::Index>(vertices_.size()), 3);
    for (std::size_t i = 0; i < vertices_.size(); ++i) {
      for (int d = 0; d < 3; ++d) m.positions(static_cast<Eigen::Index>(i), d) = vertices_[i][d];
    }
    m.triangles.resize(static_cast<Eigen::Index>(triangles_.size()), 3);
    for (std::size_t i = 0; i < triangles_.size(); ++i) {
      for (int d = 0; d < 3; ++d) m.triangles(static_cast<Eigen::Index>(i), d) = triangles_[i][d];
    }
    return m;
  }

 private:
  const Limits& limits_;
  std::vector<std::array<double, 3>> vertices_;
  std::vector<std::array<std::int32_t, 3>> triangles_;
};

inline Status parse_error(const std::string& format, const std::string& what) {
  return Status(ErrorCode::kParseError, format + ": " + what);
}

}  // namespace turnstyle::io::detail
