#include "turnstyle/mesh/neighborhood.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <numeric>

#include "turnstyle/base/parallel.h"
#include "turnstyle/base/random.h"

namespace turnstyle {

namespace {

/// Sorts `v` (values in [0, bound)) ascending: an LSD radix sort by bytes for the hundreds of
/// hits of a patch, where std::sort's comparisons mispredict; std::sort for a few.
void sort_indices(std::vector<std::int32_t>& v, std::int64_t bound) {
  if (v.size() < 64) {
    std::sort(v.begin(), v.end());
    return;
  }
  std::vector<std::int32_t> scratch(v.size());
  for (int shift = 0; shift < 32 && (bound - 1) >> shift > 0; shift += 8) {
    std::size_t start[257] = {};
    for (std::int32_t x : v) ++start[((static_cast<std::uint32_t>(x) >> shift) & 0xff) + 1];
    for (int b = 0; b < 256; ++b) start[b + 1] += start[b];
    for (std::int32_t x : v) scratch[start[(static_cast<std::uint32_t>(x) >> shift) & 0xff]++] = x;
    v.swap(scratch);
  }
}

}  // namespace

struct PointIndex::Entry {
  double x[3];
  std::int32_t index;
};

PointIndex::PointIndex(Eigen::Matrix<double, Eigen::Dynamic, 3> points, Split split) {
  // The points themselves are partitioned, not indices into them: each split reads one
  // contiguous block instead of a cache miss per coordinate.
  const auto n = static_cast<std::size_t>(points.rows());
  std::vector<Entry> entries(n);
  for (std::size_t i = 0; i < n; ++i) {
    const auto r = static_cast<Eigen::Index>(i);
    entries[i] = Entry{{points(r, 0), points(r, 1), points(r, 2)}, static_cast<std::int32_t>(i)};
  }
  points.resize(0, 3);
  nodes_.reserve(2 * n / 8 + 2);
  if (n > 0) build(entries, 0, static_cast<std::int32_t>(n), 0, split);
  points_.resize(static_cast<Eigen::Index>(n), 3);
  order_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    for (int d = 0; d < 3; ++d) points_(static_cast<Eigen::Index>(i), d) = entries[i].x[d];
    order_[i] = entries[i].index;
  }
}

std::int32_t PointIndex::build(std::vector<Entry>& entries, std::int32_t begin, std::int32_t end, int depth, Split how) {
  const auto id = static_cast<std::int32_t>(nodes_.size());
  nodes_.push_back({begin, end});
  if (end - begin <= 16 || depth > 48) return id;
  // Split the widest dimension of the box at the median.
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (std::int32_t i = begin; i < end; ++i) {
    for (int d = 0; d < 3; ++d) {
      lo[d] = std::min(lo[d], entries[static_cast<std::size_t>(i)].x[d]);
      hi[d] = std::max(hi[d], entries[static_cast<std::size_t>(i)].x[d]);
    }
  }
  int axis = 0;
  for (int d = 1; d < 3; ++d) {
    if (hi[d] - lo[d] > hi[axis] - lo[axis]) axis = d;
  }
  std::int32_t mid = begin;
  double split = 0.0;
  if (how == Split::kSampledMedian) {
    // The median of 31 evenly spaced points; then the points below it are moved to the front
    // (the left child: coordinates < split, the right one ≥ split, as the search assumes).
    double sample[31];
    const std::int64_t n = end - begin;
    for (std::int64_t k = 0; k < 31; ++k) sample[k] = entries[static_cast<std::size_t>(begin + n * (2 * k + 1) / 62)].x[axis];
    std::nth_element(sample, sample + 15, sample + 31);
    split = sample[15];
    for (std::int32_t i = begin; i < end; ++i) {
      const Entry e = entries[static_cast<std::size_t>(i)];
      const bool below = e.x[axis] < split;
      entries[static_cast<std::size_t>(i)] = entries[static_cast<std::size_t>(mid)];
      entries[static_cast<std::size_t>(mid)] = e;
      mid += below;
    }
  }
  if (mid == begin || mid == end) {  // kMedian, or a sampled median no point lies below (ties)
    mid = begin + (end - begin) / 2;
    std::nth_element(entries.begin() + begin, entries.begin() + mid, entries.begin() + end,
                     [axis](const Entry& a, const Entry& b) { return a.x[axis] < b.x[axis]; });
    split = entries[static_cast<std::size_t>(mid)].x[axis];
  }
  const std::int32_t left = build(entries, begin, mid, depth + 1, how);
  const std::int32_t right = build(entries, mid, end, depth + 1, how);
  nodes_[id].axis = static_cast<std::int8_t>(axis);
  nodes_[id].split = split;
  nodes_[id].left = left;
  nodes_[id].right = right;
  return id;
}

void PointIndex::radius_search(const Eigen::Vector3d& q, double r, std::vector<std::int32_t>& out) const {
  visit_within(q, r, [&](std::int32_t i) {
    out.push_back(i);
    return true;
  });
}

int PointIndex::count_within(const Eigen::Vector3d& q, double r, int limit) const {
  int count = 0;
  if (limit > 0) visit_within(q, r, [&](std::int32_t) { return ++count < limit; });
  return count;
}

Result<SurfaceNeighborhoods> SurfaceNeighborhoods::build(const Mesh& mesh, const NeighborhoodOptions& options) {
  TS_ASSIGN_OR_RETURN(SurfaceSampler sampler, SurfaceSampler::build(mesh));
  return build(mesh, sampler, options);
}

Result<SurfaceNeighborhoods> SurfaceNeighborhoods::build(const Mesh& mesh, const SurfaceSampler& sampler, const NeighborhoodOptions& options) {
  if (options.target_points < 4 || options.max_points < options.target_points || options.dense_samples < 64) {
    return Status(ErrorCode::kInvalidArgument, "neighborhoods: need target_points ≥ 4, max_points ≥ target, ≥ 64 samples");
  }
  SurfaceNeighborhoods n;
  n.mesh_copy_ = mesh;
  n.options_ = options;
  // Two independent halves, concurrently when threads allow: the dense sampling with its
  // prefix trees, and the face data with the centroid and vertex trees.
  auto sampled = [&]() -> Status {
    n.dense_ = sampler.sample(options.dense_samples, options.seed);
    // Prefix lengths: the full set, then halving down to 4 × target (the full set always, also
    // when it is smaller than that).
    for (std::int64_t size = options.dense_samples; size == options.dense_samples || size >= 4 * options.target_points; size /= 2) {
      n.level_sizes_.push_back(size);
      n.levels_.emplace_back(n.dense_.positions.topRows(size), PointIndex::Split::kSampledMedian);
    }
    return Status();
  };
  auto faces = [&] {
    n.face_area_ = face_areas(mesh);
    n.face_normal_ = face_normals(mesh);
    n.area_ = n.face_area_.sum();
    Eigen::Matrix<double, Eigen::Dynamic, 3> centroids(mesh.num_faces(), 3);
    for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
      const Eigen::Vector3d c = (mesh.positions.row(mesh.triangles(f, 0)) + mesh.positions.row(mesh.triangles(f, 1)) +
                                 mesh.positions.row(mesh.triangles(f, 2))).transpose() / 3.0;
      centroids.row(f) = c.transpose();
      for (int k = 0; k < 3; ++k) {
        n.max_centroid_reach_ = std::max(n.max_centroid_reach_, (mesh.positions.row(mesh.triangles(f, k)).transpose() - c).norm());
      }
    }
    // The sparse path draws from the triangles in the order the centroid tree finds them: that
    // tree's layout is part of what the descriptors are (DescriptorSet::kVersion). The others
    // are only counted or sorted, so any layout gives the same patches.
    n.centroids_ = PointIndex(std::move(centroids), PointIndex::Split::kMedian);
    n.vertices_ = PointIndex(mesh.positions, PointIndex::Split::kSampledMedian);
    return Status();
  };
  TS_RETURN_IF_ERROR(parallel_for(2, options.threads, [&](std::size_t half) { return half == 0 ? sampled() : faces(); }));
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
    sort_indices(hits, level_sizes_[level]);  // the tree's order is not part of the contract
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
  // Too sparse: sample the surface inside the ball directly. Each triangle that meets the ball
  // proposes points uniformly in a rectangle of its plane: its bounding box in a frame along
  // its longest edge, cut to the square around the disc its plane cuts from the ball; a point
  // counts when it is in the triangle and in the disc. (Drawing on the whole triangle and
  // keeping what falls in the ball rejected nearly everything on a long CAD sliver or a
  // triangle much larger than the ball.) Choosing triangles by rectangle area keeps the
  // accepted points uniform on the surface within the ball.
  hits.clear();
  centroids_.radius_search(centre, r + max_centroid_reach_, hits);
  struct Proposal {
    std::int32_t face;
    Eigen::Vector3d origin, e1, e2;  // the longest edge's start, along it, across it (in plane)
    double length, cx, cy;           // the triangle: (0, 0), (length, 0), (cx, cy), cy > 0
    double fx, fy, rho2;             // the disc: centre and squared radius
    double x0, x1, y0, y1;           // the rectangle drawn from
  };
  std::vector<Proposal> proposals;
  std::vector<double> cumulative;
  double total = 0;
  for (std::int32_t f : hits) {
    const Eigen::Vector3d n = face_normal_.row(f).transpose();
    Eigen::Vector3d v[3];
    for (int k = 0; k < 3; ++k) v[k] = mesh.positions.row(mesh.triangles(f, k)).transpose();
    const double height = n.dot(centre - v[0]);
    if (!(std::abs(height) <= r) || !(face_area_(f) > 0)) continue;
    int k = 0;  // the longest edge v[k] → v[k+1], in the face's winding (so cy > 0)
    for (int j = 1; j < 3; ++j) {
      if ((v[(j + 1) % 3] - v[j]).squaredNorm() > (v[(k + 1) % 3] - v[k]).squaredNorm()) k = j;
    }
    Proposal q{.face = f, .origin = v[k], .e1 = v[(k + 1) % 3] - v[k], .e2 = {}, .length = 0, .cx = 0, .cy = 0,
               .fx = 0, .fy = 0, .rho2 = r * r - height * height, .x0 = 0, .x1 = 0, .y0 = 0, .y1 = 0};
    q.length = q.e1.norm();
    q.e1 /= q.length;
    q.e2 = n.cross(q.e1);
    const Eigen::Vector3d c = v[(k + 2) % 3] - q.origin, foot = centre - height * n - q.origin;
    q.cx = c.dot(q.e1);
    q.cy = c.dot(q.e2);
    q.fx = foot.dot(q.e1);
    q.fy = foot.dot(q.e2);
    const double rho = std::sqrt(q.rho2);
    q.x0 = std::max(0.0, q.fx - rho);
    q.x1 = std::min(q.length, q.fx + rho);
    q.y0 = std::max(0.0, q.fy - rho);
    q.y1 = std::min(q.cy, q.fy + rho);
    if (!(q.x1 > q.x0 && q.y1 > q.y0)) continue;
    proposals.push_back(q);
    cumulative.push_back(total += (q.x1 - q.x0) * (q.y1 - q.y0));
  }
  if (proposals.empty()) return out;
  std::vector<Eigen::Vector3d> pts, nrm;
  const int attempts = 200 * options_.max_points;
  for (int a = 0; a < attempts && static_cast<int>(pts.size()) < options_.target_points && total > 0; ++a) {
    const auto it = std::upper_bound(cumulative.begin(), cumulative.end(), rng.uniform() * total);
    const Proposal& q = proposals[static_cast<std::size_t>(std::min<std::ptrdiff_t>(it - cumulative.begin(), proposals.size() - 1))];
    const double x = q.x0 + (q.x1 - q.x0) * rng.uniform(), y = q.y0 + (q.y1 - q.y0) * rng.uniform();
    // In the disc, and left of the edges (length, 0) → (cx, cy) and (cx, cy) → (0, 0).
    if ((x - q.fx) * (x - q.fx) + (y - q.fy) * (y - q.fy) > q.rho2) continue;
    if ((q.cx - q.length) * y - q.cy * (x - q.length) < 0 || q.cy * x - q.cx * y < 0) continue;
    pts.push_back(q.origin + x * q.e1 + y * q.e2);
    nrm.push_back(face_normal_.row(q.face).transpose());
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
