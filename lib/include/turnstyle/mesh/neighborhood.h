// Neighbourhoods of surface points: a k-d tree over points, and the bounded local samplings
// that local descriptors are computed from (thesis §3.1.1, §7.4.2, Figure 7.13).
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "turnstyle/mesh/mesh.h"
#include "turnstyle/mesh/sampling.h"

namespace turnstyle {

/// A static k-d tree over #P by 3 points (median splits, leaves of ≤ 16 points).
class PointIndex {
 public:
  /// How a node's points are split along its widest axis. Searches find the same points either
  /// way; what differs is the order they come in and the build time.
  enum class Split {
    kMedian,         ///< at the exact median (std::nth_element): the order descriptors were defined with
    kSampledMedian,  ///< at the median of 31 of its points, in one branch-free pass: twice as fast to build
  };
  PointIndex() = default;
  explicit PointIndex(Eigen::Matrix<double, Eigen::Dynamic, 3> points, Split split = Split::kMedian);

  /// Indices of the points within distance r of q (any order), appended to `out`.
  void radius_search(const Eigen::Vector3d& q, double r, std::vector<std::int32_t>& out) const;
  /// The number of points within distance r of q, counted up to `limit` (the search stops there).
  int count_within(const Eigen::Vector3d& q, double r, int limit) const;
  std::int64_t size() const { return points_.rows(); }
  /// Calls visit(index) for the points within distance r of q (any order) while it returns true.
  template <class Visit>
  void visit_within(const Eigen::Vector3d& q, double r, Visit&& visit) const;

 private:
  struct Node {
    std::int32_t begin, end;  // range in order_
    std::int32_t left = -1, right = -1;
    std::int8_t axis = -1;    // −1: leaf
    double split = 0.0;
  };
  struct Entry;  // a point with its caller's index, permuted in place while the tree is built
  std::int32_t build(std::vector<Entry>& entries, std::int32_t begin, std::int32_t end, int depth, Split split);

  // Row-major and, once built, in the tree's order (a leaf's points are one contiguous block;
  // column-major rows picked by index were a cache miss per coordinate).
  Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> points_;
  std::vector<std::int32_t> order_;  // order_[i]: the caller's index of points_.row(i)
  std::vector<Node> nodes_;
};

template <class Visit>
void PointIndex::visit_within(const Eigen::Vector3d& q, double r, Visit&& visit) const {
  if (nodes_.empty()) return;
  const double r2 = r * r;
  std::int32_t stack[128];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& n = nodes_[stack[--top]];
    if (n.axis < 0) {
      for (std::int32_t i = n.begin; i < n.end; ++i) {
        if ((points_.row(i).transpose() - q).squaredNorm() <= r2 && !visit(order_[static_cast<std::size_t>(i)])) return;
      }
      continue;
    }
    const double d = q(n.axis) - n.split;
    if (d - r <= 0 && top < 127) stack[top++] = n.left;
    if (d + r >= 0 && top < 127) stack[top++] = n.right;
  }
}

/// Points (with their face normals) sampled within a ball on the surface.
struct Patch {
  Eigen::Matrix<double, Eigen::Dynamic, 3> points;
  Eigen::Matrix<double, Eigen::Dynamic, 3> normals;
};

struct NeighborhoodOptions {
  std::int64_t dense_samples = 200'000;  ///< one uniform sampling of the surface, made once
  int target_points = 64;                ///< points wanted in a patch
  int max_points = 96;                   ///< bound on a patch, whatever the radius
  std::uint64_t seed = 7;
  unsigned threads = 1;                  ///< build(): workers for its trees (0 = hardware concurrency)
};

/// Patches of one surface at any radius. The dense sampling is in random order, so every
/// prefix is itself uniform: a query of radius r searches the shortest prefix that still
/// holds ~target_points in a ball of that radius (one k-d tree per prefix length), so large
/// radii stay cheap; when even the full sampling is too sparse for r, points are drawn
/// directly from the triangles near the centre. Thread-safe after construction.
class SurfaceNeighborhoods {
 public:
  static Result<SurfaceNeighborhoods> build(const Mesh& mesh, const NeighborhoodOptions& options = {});
  /// The same, its dense sampling drawn by `sampler` (of the same mesh).
  static Result<SurfaceNeighborhoods> build(const Mesh& mesh, const SurfaceSampler& sampler, const NeighborhoodOptions& options = {});

  /// Surface points within distance r of `centre` (at most max_points), deterministic for
  /// a given (centre, r, salt).
  Patch patch(const Eigen::Vector3d& centre, double r, std::uint64_t salt = 0) const;

  double surface_area() const { return area_; }

  /// Whether the mesh resolves the ball of radius r around `centre`: at least `vertices` of its
  /// vertices lie within it. With fewer the surface there is a few flat facets, and what a
  /// patch measures (curvature, covariance, slippage) is the triangulation, not the shape.
  bool resolves(const Eigen::Vector3d& centre, double r, int vertices) const {
    return vertices_.count_within(centre, r, vertices) >= vertices;
  }

 private:
  Mesh mesh_copy_;
  NeighborhoodOptions options_;
  SurfaceSamples dense_;
  std::vector<std::int64_t> level_sizes_;
  std::vector<PointIndex> levels_;
  PointIndex centroids_;
  PointIndex vertices_;
  Eigen::VectorXd face_area_;
  Eigen::Matrix<double, Eigen::Dynamic, 3> face_normal_;
  double max_centroid_reach_ = 0.0;
  double area_ = 0.0;
};

}  // namespace turnstyle
