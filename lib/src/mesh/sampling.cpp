#include "turnstyle/mesh/sampling.h"

#include <algorithm>
#include <cmath>

#include "turnstyle/base/random.h"

namespace turnstyle {

namespace {

/// The face a uniform pick in [0, total) of the cumulative face areas falls in: the first f
/// with cumulative[f] > pick, exactly std::upper_bound's, found among the few faces of the
/// pick's bucket (one bucket per face, equal widths) instead of over the whole table.
class FacePicker {
 public:
  explicit FacePicker(const std::vector<double>& cumulative) : cumulative_(cumulative) {
    const std::size_t n = cumulative.size();
    buckets_ = std::max<std::size_t>(n, 1);
    width_ = n ? cumulative.back() / static_cast<double>(buckets_) : 0.0;
    edge_.resize(buckets_ + 1);
    first_.resize(buckets_ + 1);
    std::size_t f = 0;
    for (std::size_t k = 0; k <= buckets_; ++k) {
      edge_[k] = static_cast<double>(k) * width_;
      while (f < n && !(cumulative[f] > edge_[k])) ++f;
      first_[k] = f;
    }
  }

  std::size_t face(double pick) const {
    // Every face before first_[k] ends at or below edge_[k] ≤ pick, and the face at
    // first_[k + 1] ends above edge_[k + 1] > pick; a pick rounded into the wrong bucket (or a
    // table whose widths are not finite) searches the whole table.
    const double q = width_ > 0 ? pick / width_ : -1.0;
    const std::size_t k = q >= 0 && q < static_cast<double>(buckets_) ? static_cast<std::size_t>(q) : 0;
    if (q >= 0 && q < static_cast<double>(buckets_) && edge_[k] <= pick && pick < edge_[k + 1]) {
      return static_cast<std::size_t>(std::upper_bound(cumulative_.begin() + static_cast<std::ptrdiff_t>(first_[k]),
                                                       cumulative_.begin() + static_cast<std::ptrdiff_t>(first_[k + 1]), pick) -
                                      cumulative_.begin());
    }
    return static_cast<std::size_t>(std::upper_bound(cumulative_.begin(), cumulative_.end(), pick) - cumulative_.begin());
  }

 private:
  const std::vector<double>& cumulative_;
  std::size_t buckets_ = 1;
  double width_ = 0.0;
  std::vector<double> edge_;
  std::vector<std::size_t> first_;
};

}  // namespace

Result<SurfaceSamples> sample_surface(const Mesh& mesh, std::int64_t count, std::uint64_t seed) {
  TS_RETURN_IF_ERROR(check_mesh(mesh));
  if (count < 0) return Status(ErrorCode::kInvalidArgument, "sample count must be non-negative");
  const Eigen::VectorXd areas = face_areas(mesh);
  std::vector<double> cumulative(static_cast<std::size_t>(areas.size()));
  double total = 0.0;
  for (Eigen::Index f = 0; f < areas.size(); ++f) cumulative[f] = (total += areas(f));
  if (!(total > 0.0)) return Status(ErrorCode::kDegenerateInput, "cannot sample a surface of zero area");
  const auto normals = face_normals(mesh);
  SurfaceSamples out;
  out.positions.resize(count, 3);
  out.normals.resize(count, 3);
  out.faces.resize(static_cast<std::size_t>(count));
  const FacePicker picker(cumulative);
  Rng rng(seed);
  for (std::int64_t s = 0; s < count; ++s) {
    const double pick = rng.uniform() * total;
    const auto f = static_cast<Eigen::Index>(std::min<std::size_t>(picker.face(pick), static_cast<std::size_t>(areas.size() - 1)));
    const double r1 = std::sqrt(rng.uniform()), r2 = rng.uniform();
    out.positions.row(s) = (1 - r1) * mesh.positions.row(mesh.triangles(f, 0)) +
                           r1 * (1 - r2) * mesh.positions.row(mesh.triangles(f, 1)) +
                           r1 * r2 * mesh.positions.row(mesh.triangles(f, 2));
    out.normals.row(s) = normals.row(f);
    out.faces[static_cast<std::size_t>(s)] = static_cast<std::int32_t>(f);
  }
  return out;
}

}  // namespace turnstyle
