#include "turnstyle/spectral/laplacian.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

namespace turnstyle {
namespace {

using Vec3 = Eigen::Vector3d;

/// The cotangents of a triangle's three angles, corner k opposite edge (k+1, k+2). cot = dot /
/// |cross|, and |cross| is twice the area at every corner, so the triple is (d₀, d₁, d₂)/2A.
/// Where one would exceed kCotangentBound the whole triple is scaled down to it,
/// bound · d / max|d|: a positive multiple of the exact triple (its limit as A → 0 on a zero-area
/// triangle), so the triangle's stiffness stays positive semi-definite. Clamping each cotangent
/// on its own does not: on CGAL's `man.off` five clamped slivers gave L two eigenvalues below
/// −1600/area, and the eigensolver's inertia counts could never be met.
std::array<double, 3> triangle_cotangents(const Vec3 (&p)[3], std::int64_t& clamped) {
  std::array<double, 3> d{};
  double largest = 0;
  for (int k = 0; k < 3; ++k) {
    const Vec3 u = p[(k + 1) % 3] - p[k], v = p[(k + 2) % 3] - p[k];
    d[static_cast<std::size_t>(k)] = u.dot(v);
    largest = std::max(largest, std::abs(d[static_cast<std::size_t>(k)]));
  }
  const double twice_area = (p[1] - p[0]).cross(p[2] - p[0]).norm();
  double scale = twice_area > 0 ? 1.0 / twice_area : 0.0;
  if (twice_area == 0 || largest * scale > kCotangentBound) {
    scale = largest > 0 ? kCotangentBound / largest : 0.0;
    ++clamped;
  }
  return {d[0] * scale, d[1] * scale, d[2] * scale};
}

}  // namespace

Result<CotanLaplacian> cotan_laplacian(const Mesh& mesh) {
  TS_RETURN_IF_ERROR(check_mesh(mesh));
  CotanLaplacian out;
  const Eigen::Index n = mesh.num_vertices();
  std::vector<Eigen::Triplet<double>> t;
  t.reserve(static_cast<std::size_t>(12 * mesh.num_faces()));
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    const Vec3 p[3] = {mesh.positions.row(mesh.triangles(f, 0)), mesh.positions.row(mesh.triangles(f, 1)),
                       mesh.positions.row(mesh.triangles(f, 2))};
    const std::array<double, 3> cot = triangle_cotangents(p, out.clamped_cotangents);
    for (int k = 0; k < 3; ++k) {
      const int i = mesh.triangles(f, (k + 1) % 3), j = mesh.triangles(f, (k + 2) % 3);
      const double w = 0.5 * cot[static_cast<std::size_t>(k)];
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
