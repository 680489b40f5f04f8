#include "turnstyle/neighborhood.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <numeric>

#include "turnstyle/random.h"

namespace turnstyle {

PointIndex::PointIndex(Eigen::Matrix<double, Eigen::Dynamic, 3> points) : points_(std::move(points)) {
  order_.resize(static_cast<std::size_t>(points_.rows()));
  std::iota(order_.begin(), order_.end(), 0);
  nodes_.reserve(static_cast<std::size_t>(2 * points_.rows() / 8 + 2));
  if (points_.rows() > 0) build(0, static_cast<std::int32_t>(points_.rows()), 0);
  Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> ordered(points_.rows(), 3);
  for (std::size_t i = 0; i < order_.size(); ++i) ordered.row(static_cast<Eigen::Index>(i)) = points_.row(order_[i]);
  points_ = std::move(ordered);
}

std::int32_t PointIndex::build(std::int32_t begin, std::int32_t end, int depth) {
  const auto id = static_cast<std::int32_t>(nodes_.size());
  nodes_.push_back({begin, end});
  if (end - begin <= 16 || depth > 48) return id;
  // Split the widest dimension of the box at the median.
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = Eigen::Vector3d::Constant(-INFINITY);
  for (std::int32_t i = begin; i < end; ++i) {
    lo = lo.cwiseMin(points_.row(order_[i]).transpose());
    hi = hi.cwiseMax(points_.row(order_[i]).transpose());
  }
  int axis = 0;
  (hi - lo).maxCoeff(&axis);
  const std::int32_t mid = begin + (end - begin) / 2;
  std::nth_element(order_.begin() + begin, order_.begin() + mid, order_.begin() + end,
                   [&](std::int32_t a, std::int32_t b) { return points_(a, axis) < points_(b, axis); });
  const double split = points_(order_[mid], axis);
  const std::int32_t left = build(begin, mid, depth + 1);
  const std::int32_t right = build(mid, end, depth + 1);
  nodes_[id].axis = static_cast<std::int8_t>(axis);
  nodes_[id].split = split;
  nodes_[id].left = left;
  nodes_[id].right = right;
  return id;
}

void PointIndex::radius_search(const Eigen::Vector3d& q, double r, std::vector<std::int32_t>& out) const {
  if (nodes_.empty()) return;
  const double r2 = r * r;
  std::int32_t stack[128];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& n = nodes_[stack[--top]];
    if (n.axis < 0) {
      for (std::int32_t i = n.begin; i < n.end; ++i) {
        if ((points_.row(i).transpose() - q).squaredNorm() <= r2) out.push_back(order_[static_cast<std::size_t>(i)]);
      }
      continue;
    }
    const double d = q(n.axis) - n.split;
    if (d - r <= 0 && top < 127) stack[top++] = n.left;
    if (d + r >= 0 && top < 127) stack[top++] = n.right;
  }
}

Result<SurfaceNeighborhoods> SurfaceNeighborhoods::build(const Mesh& mesh, const NeighborhoodOptions& options) {
  if (options.target_points < 4 || options.max_points < options.target_points || options.dense_samples < 64) {
    return Status(ErrorCode::kInvalidArgument, "neighborhoods: need target_points ≥ 4, max_points ≥ target, ≥ 64 samples");
  }
  SurfaceNeighborhoods n;
  n.mesh_copy_ = mesh;
  n.options_ = options;
  TS_ASSIGN_OR_RETURN(n.dense_, sample_surface(mesh, options.dense_samples, options.seed));
  n.face_area_ = face_areas(mesh);
  n.face_normal_ = face_normals(mesh);
  n.area_ = n.face_area_.sum();
  // Prefix lengths: the full set, then halving down to 4 × target (the full set always, also
  // when it is smaller than that).
  for (std::int64_t size = options.dense_samples; size == options.dense_samples || size >= 4 * options.target_points; size /= 2) {
    n.level_sizes_.push_back(size);
    n.levels_.emplace_back(n.dense_.positions.topRows(size));
  }
  Eigen::Matrix<double, Eigen::Dynamic, 3> centroids(mesh.num_faces(), 3);
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    const Eigen::Vector3d c = (mesh.positions.row(mesh.triangles(f, 0)) + mesh.positions.row(mesh.triangles(f, 1)) +
                               mesh.positions.row(mesh.triangles(f, 2))).transpose() / 3.0;
    centroids.row(f) = c.transpose();
    for (int k = 0; k < 3; ++k) {
      n.max_centroid_reach_ = std::max(n.max_centroid_reach_, (mesh.positions.row(mesh.triangles(f, k)).transpose() - c).norm());
    }
  }
  n.centroids_ = PointIndex(std::move(centroids));
  return n;
}

Patch SurfaceNeighborhoods::patch(const Eigen::Vector3d& centre, double r, std::uint64_t salt) const {
  Patch out;
  const Mesh& mesh = mesh_copy_;
  std::vector<std::int32_t> hits;
  // Expected count in a ball of radius r for a prefix of size N: N·πr²/A (a flat estimate).
  const double per_sample = M_PI * r * r / std::max(area_, 1e-300);
  std::size_t level = 0;
  while (level + 1 < levels_.size() && static_cast<double>(level_sizes_[level + 1]) * per_sample >= 2.0 * options_.target_points) {
    ++level;
  }
  levels_[level].radius_search(centre, r, hits);
  std::uint64_t seed = 0x9e3779b97f4a7c15ULL ^ salt;
  for (double x : {centre.x(), centre.y(), centre.z(), r}) seed = (seed ^ std::bit_cast<std::uint64_t>(x)) * 0x100000001b3ULL;
  Rng rng(seed);
  if (static_cast<int>(hits.size()) >= options_.target_points / 2) {
    std::sort(hits.begin(), hits.end());  // the tree's order is not part of the contract
    // A uniform subset of at most max_points (partial Fisher–Yates).
    const std::size_t count = std::min<std::size_t>(hits.size(), static_cast<std::size_t>(options_.max_points));
    for (std::size_t i = 0; i < count && count < hits.size(); ++i) std::swap(hits[i], hits[i + rng.below(hits.size() - i)]);
    const std::size_t first = 0;
    out.points.resize(static_cast<Eigen::Index>(count), 3);
    out.normals.resize(static_cast<Eigen::Index>(count), 3);
    for (std::size_t i = 0; i < count; ++i) {
      out.points.row(static_cast<Eigen::Index>(i)) = dense_.positions.row(hits[first + i]);
      out.normals.row(static_cast<Eigen::Index>(i)) = dense_.normals.row(hits[first + i]);
    }
    return out;
  }
  // Too sparse: sample the triangles near the centre directly, keeping points inside the ball.
  hits.clear();
  centroids_.radius_search(centre, r + max_centroid_reach_, hits);
  if (hits.empty()) return out;
  std::vector<double> cumulative(hits.size());
  double total = 0;
  for (std::size_t i = 0; i < hits.size(); ++i) cumulative[i] = (total += face_area_(hits[i]));
  std::vector<Eigen::Vector3d> pts, nrm;
  const int attempts = 200 * options_.max_points;
  for (int a = 0; a < attempts && static_cast<int>(pts.size()) < options_.target_points && total > 0; ++a) {
    const auto it = std::upper_bound(cumulative.begin(), cumulative.end(), rng.uniform() * total);
    const std::int32_t f = hits[static_cast<std::size_t>(std::min<std::ptrdiff_t>(it - cumulative.begin(), hits.size() - 1))];
    const double r1 = std::sqrt(rng.uniform()), r2 = rng.uniform();
    const Eigen::Vector3d p = (1 - r1) * mesh.positions.row(mesh.triangles(f, 0)).transpose() +
                              r1 * (1 - r2) * mesh.positions.row(mesh.triangles(f, 1)).transpose() +
                              r1 * r2 * mesh.positions.row(mesh.triangles(f, 2)).transpose();
    if ((p - centre).norm() > r) continue;
    pts.push_back(p);
    nrm.push_back(face_normal_.row(f).transpose());
  }
  out.points.resize(static_cast<Eigen::Index>(pts.size()), 3);
  out.normals.resize(static_cast<Eigen::Index>(pts.size()), 3);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    out.points.row(static_cast<Eigen::Index>(i)) = pts[i].transpose();
    out.normals.row(static_cast<Eigen::Index>(i)) = nrm[i].transpose();
  }
  return out;
}

}  // namespace turnstyle
