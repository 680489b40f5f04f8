#include "turnstyle/mesh/sampling.h"

#include <algorithm>
#include <cmath>

#include "turnstyle/base/random.h"

namespace turnstyle {

Result<SurfaceSampler> SurfaceSampler::build(const Mesh& mesh) {
  TS_RETURN_IF_ERROR(check_mesh(mesh));
  SurfaceSampler s(mesh);
  const Eigen::VectorXd areas = face_areas(mesh);
  const auto n = static_cast<std::size_t>(areas.size());
  s.cumulative_.resize(n);
  for (std::size_t f = 0; f < n; ++f) s.cumulative_[f] = (s.total_ += areas(static_cast<Eigen::Index>(f)));
  if (!(s.total_ > 0.0)) return Status(ErrorCode::kDegenerateInput, "cannot sample a surface of zero area");
  s.normals_ = face_normals(mesh);
  const std::size_t buckets = std::max<std::size_t>(n, 1);
  s.width_ = n ? s.cumulative_.back() / static_cast<double>(buckets) : 0.0;
  s.edge_.resize(buckets + 1);
  s.first_.resize(buckets + 1);
  std::size_t f = 0;
  for (std::size_t k = 0; k <= buckets; ++k) {
    s.edge_[k] = static_cast<double>(k) * s.width_;
    while (f < n && !(s.cumulative_[f] > s.edge_[k])) ++f;
    s.first_[k] = f;
  }
  return s;
}

/// The face a uniform pick in [0, total) of the cumulative face areas falls in: the first f
/// with cumulative[f] > pick, exactly std::upper_bound's, found among the few faces of the
/// pick's bucket instead of over the whole table.
std::size_t SurfaceSampler::face_of(double pick) const {
  // Every face before first_[k] ends at or below edge_[k] ≤ pick, and the face at
  // first_[k + 1] ends above edge_[k + 1] > pick; a pick rounded into the wrong bucket (or a
  // table whose widths are not finite) searches the whole table.
  const std::size_t buckets = edge_.size() - 1;
  const double q = width_ > 0 ? pick / width_ : -1.0;
  const bool in_range = q >= 0 && q < static_cast<double>(buckets);
  const std::size_t k = in_range ? static_cast<std::size_t>(q) : 0;
  const auto begin = cumulative_.begin();
  if (in_range && edge_[k] <= pick && pick < edge_[k + 1]) {
    return static_cast<std::size_t>(std::upper_bound(begin + static_cast<std::ptrdiff_t>(first_[k]), begin + static_cast<std::ptrdiff_t>(first_[k + 1]), pick) -
                                    begin);
  }
  return static_cast<std::size_t>(std::upper_bound(begin, cumulative_.end(), pick) - begin);
}

SurfaceSamples SurfaceSampler::sample(std::int64_t count, std::uint64_t seed) const {
  const Mesh& mesh = *mesh_;
  count = std::max<std::int64_t>(count, 0);
  SurfaceSamples out;
  out.positions.resize(count, 3);
  out.normals.resize(count, 3);
  out.faces.resize(static_cast<std::size_t>(count));
  const std::size_t last = cumulative_.size() - 1;
  Rng rng(seed);
  for (std::int64_t s = 0; s < count; ++s) {
    const double pick = rng.uniform() * total_;
    const auto f = static_cast<Eigen::Index>(std::min(face_of(pick), last));
    const double r1 = std::sqrt(rng.uniform()), r2 = rng.uniform();
    out.positions.row(s) = (1 - r1) * mesh.positions.row(mesh.triangles(f, 0)) +
                           r1 * (1 - r2) * mesh.positions.row(mesh.triangles(f, 1)) +
                           r1 * r2 * mesh.positions.row(mesh.triangles(f, 2));
    out.normals.row(s) = normals_.row(f);
    out.faces[static_cast<std::size_t>(s)] = static_cast<std::int32_t>(f);
  }
  return out;
}

Result<SurfaceSamples> sample_surface(const Mesh& mesh, std::int64_t count, std::uint64_t seed) {
  TS_ASSIGN_OR_RETURN(SurfaceSampler sampler, SurfaceSampler::build(mesh));
  if (count < 0) return Status(ErrorCode::kInvalidArgument, "sample count must be non-negative");
  return sampler.sample(count, seed);
}

}  // namespace turnstyle
