#include "turnstyle/mesh/sampling.h"

#include <algorithm>
#include <cmath>

#include "turnstyle/base/random.h"

namespace turnstyle {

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
  Rng rng(seed);
  for (std::int64_t s = 0; s < count; ++s) {
    const double pick = rng.uniform() * total;
    auto it = std::upper_bound(cumulative.begin(), cumulative.end(), pick);
    const auto f = static_cast<Eigen::Index>(std::min<std::ptrdiff_t>(it - cumulative.begin(), areas.size() - 1));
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
