#include "turnstyle/laplacian.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace turnstyle {
namespace {

using Vec3 = Eigen::Vector3d;

/// cot of the angle between u and v, clamped.
double cotangent(const Vec3& u, const Vec3& v, std::int64_t& clamped) {
  const double c = u.dot(v), s = u.cross(v).norm();
  double cot = s > 0 ? c / s : (c >= 0 ? kCotangentBound : -kCotangentBound);
  if (!std::isfinite(cot) || std::abs(cot) > kCotangentBound) {
    cot = std::clamp(std::isfinite(cot) ? cot : (c >= 0 ? kCotangentBound : -kCotangentBound), -kCotangentBound,
                     kCotangentBound);
    ++clamped;
  }
  return cot;
}

}  // namespace

Result<CotanLaplacian> cotan_laplacian(const Mesh& mesh) {
  TS_RETURN_IF_ERROR(check_mesh(mesh));
  CotanLaplacian out;
  const Eigen::Index n = mesh.num_vertices();
  std::vector<Eigen::Triplet<double>> t;
  t.reserve(static_cast<std::size_t>(12 * mesh.num_faces()));
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const int i = mesh.triangles(f, (k + 1) % 3), j = mesh.triangles(f, (k + 2) % 3), o = mesh.triangles(f, k);
      const Vec3 pi = mesh.positions.row(i), pj = mesh.positions.row(j), po = mesh.positions.row(o);
      const double w = 0.5 * cotangent(pi - po, pj - po, out.clamped_cotangents);
      t.emplace_back(i, j, -w);
      t.emplace_back(j, i, -w);
      t.emplace_back(i, i, w);
      t.emplace_back(j, j, w);
    }
  }
  out.L.resize(n, n);
  out.L.setFromTriplets(t.begin(), t.end());
  out.L.makeCompressed();
  return out;
}

Result<SparseMatrix> mass_matrix(const Mesh& mesh, MassKind kind) {
  TS_RETURN_IF_ERROR(check_mesh(mesh));
  const Eigen::Index n = mesh.num_vertices();
  Eigen::VectorXd m = Eigen::VectorXd::Zero(n);
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    const int v[3] = {mesh.triangles(f, 0), mesh.triangles(f, 1), mesh.triangles(f, 2)};
    const Vec3 p[3] = {mesh.positions.row(v[0]), mesh.positions.row(v[1]), mesh.positions.row(v[2])};
    const double area = 0.5 * (p[1] - p[0]).cross(p[2] - p[0]).norm();
    if (kind == MassKind::kBarycentric) {
      for (int k : v) m(k) += area / 3.0;
      continue;
    }
    // Angles' cosines tell which corner, if any, is obtuse.
    double dots[3];
    for (int k = 0; k < 3; ++k) dots[k] = (p[(k + 1) % 3] - p[k]).dot(p[(k + 2) % 3] - p[k]);
    const int obtuse = dots[0] < 0 ? 0 : dots[1] < 0 ? 1 : dots[2] < 0 ? 2 : -1;
    if (obtuse >= 0) {
      for (int k = 0; k < 3; ++k) m(v[k]) += k == obtuse ? area / 2.0 : area / 4.0;
      continue;
    }
    const double twice = 2.0 * area;
    if (!(twice > 0)) continue;
    for (int k = 0; k < 3; ++k) {
      const int a = (k + 1) % 3, b = (k + 2) % 3;
      // Edge k–a is opposite corner b, edge k–b opposite corner a: cot = dot / |cross| = dot / 2A.
      m(v[k]) += ((p[a] - p[k]).squaredNorm() * dots[b] / twice + (p[b] - p[k]).squaredNorm() * dots[a] / twice) / 8.0;
    }
  }
  SparseMatrix M(n, n);
  M.reserve(Eigen::VectorXi::Constant(n, 1));
  for (Eigen::Index i = 0; i < n; ++i) M.insert(i, i) = m(i);
  M.makeCompressed();
  return M;
}

}  // namespace turnstyle
