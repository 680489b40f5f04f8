#include "turnstyle/mesh/normalize.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <vector>

#include "turnstyle/base/random.h"

namespace turnstyle {
namespace {

using Vec3 = Eigen::Vector3d;

Vec3 corner(const Mesh& mesh, Eigen::Index f, int k) { return mesh.positions.row(mesh.triangles(f, k)); }

bool inside(const Sphere& s, const Vec3& p) {
  return (p - s.centre).norm() <= s.radius * (1.0 + 1e-12) + 1e-300;
}

Sphere sphere2(const Vec3& a, const Vec3& b) { return {0.5 * (a + b), 0.5 * (a - b).norm()}; }

Sphere sphere3(const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 u = b - a, v = c - a, w = u.cross(v);
  const double w2 = w.squaredNorm();
  if (w2 <= 1e-30 * u.squaredNorm() * v.squaredNorm()) {
    // Collinear: the two farthest points span the sphere.
    Sphere s = sphere2(a, b);
    for (const Sphere& t : {sphere2(a, c), sphere2(b, c)}) {
      if (t.radius > s.radius) s = t;
    }
    return s;
  }
  const Vec3 centre = a + (u.squaredNorm() * v.cross(w) + v.squaredNorm() * w.cross(u)) / (2.0 * w2);
  return {centre, (centre - a).norm()};
}

Sphere sphere4(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  Eigen::Matrix3d A;
  A.row(0) = 2.0 * (b - a);
  A.row(1) = 2.0 * (c - a);
  A.row(2) = 2.0 * (d - a);
  const Vec3 rhs(b.squaredNorm() - a.squaredNorm(), c.squaredNorm() - a.squaredNorm(),
                 d.squaredNorm() - a.squaredNorm());
  Eigen::FullPivLU<Eigen::Matrix3d> lu(A);
  if (lu.rank() == 3) {
    const Vec3 centre = lu.solve(rhs);
    if (centre.allFinite()) return {centre, (centre - a).norm()};
  }
  // Coplanar: the largest of the triangle spheres that holds all four.
  Sphere best{Vec3::Zero(), INFINITY};
  const Vec3 p[4] = {a, b, c, d};
  for (int skip = 0; skip < 4; ++skip) {
    Vec3 q[3];
    int j = 0;
    for (int i = 0; i < 4; ++i) {
      if (i != skip) q[j++] = p[i];
    }
    const Sphere s = sphere3(q[0], q[1], q[2]);
    if (inside(s, p[skip]) && s.radius < best.radius) best = s;
  }
  return best;
}

}  // namespace

Eigen::Vector3d surface_centroid(const Mesh& mesh) {
  Vec3 sum = Vec3::Zero();
  double area = 0.0;
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    const Vec3 a = corner(mesh, f, 0), b = corner(mesh, f, 1), c = corner(mesh, f, 2);
    const double A = 0.5 * (b - a).cross(c - a).norm();
    sum += A * (a + b + c) / 3.0;
    area += A;
  }
  return area > 0.0 ? Vec3(sum / area) : Vec3::Zero();
}

Sphere bounding_sphere(const Mesh& mesh) {
  std::vector<std::uint8_t> used(static_cast<std::size_t>(mesh.num_vertices()), 0);
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    for (int k = 0; k < 3; ++k) used[mesh.triangles(f, k)] = 1;
  }
  std::vector<Vec3> p;
  for (Eigen::Index i = 0; i < mesh.num_vertices(); ++i) {
    if (used[i] && mesh.positions.row(i).allFinite()) p.emplace_back(mesh.positions.row(i));
  }
  if (p.empty()) return {};
  Rng rng(0x5eed);
  for (std::size_t i = p.size() - 1; i > 0; --i) std::swap(p[i], p[rng.below(i + 1)]);
  // Randomized incremental construction (Welzl), written as nested loops.
  Sphere s{p[0], 0.0};
  for (std::size_t i = 1; i < p.size(); ++i) {
    if (inside(s, p[i])) continue;
    s = {p[i], 0.0};
    for (std::size_t j = 0; j < i; ++j) {
      if (inside(s, p[j])) continue;
      s = sphere2(p[i], p[j]);
      for (std::size_t k = 0; k < j; ++k) {
        if (inside(s, p[k])) continue;
        s = sphere3(p[i], p[j], p[k]);
        for (std::size_t l = 0; l < k; ++l) {
          if (!inside(s, p[l])) s = sphere4(p[i], p[j], p[k], p[l]);
        }
      }
    }
  }
  return s;
}

Eigen::Matrix3d surface_covariance(const Mesh& mesh) {
  // ∫_T x xᵀ dA = A/12 (Σ vᵢvᵢᵀ + s sᵀ) with s = Σ vᵢ.
  Eigen::Matrix3d second = Eigen::Matrix3d::Zero();
  Vec3 first = Vec3::Zero();
  double area = 0.0;
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    const Vec3 a = corner(mesh, f, 0), b = corner(mesh, f, 1), c = corner(mesh, f, 2);
    const double A = 0.5 * (b - a).cross(c - a).norm();
    const Vec3 s = a + b + c;
    second += A / 12.0 * (a * a.transpose() + b * b.transpose() + c * c.transpose() + s * s.transpose());
    first += A * s / 3.0;
    area += A;
  }
  if (area <= 0.0) return Eigen::Matrix3d::Zero();
  const Vec3 centre = first / area;
  return second / area - centre * centre.transpose();
}

PcaFrame pca_frame(const Mesh& mesh) {
  PcaFrame frame;
  frame.centre = surface_centroid(mesh);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(surface_covariance(mesh));
  // Eigen sorts ascending; we want descending.
  for (int i = 0; i < 3; ++i) {
    frame.variances(i) = eig.eigenvalues()(2 - i);
    frame.axes.col(i) = eig.eigenvectors().col(2 - i);
  }
  if (frame.axes.determinant() < 0.0) frame.axes.col(2) = -frame.axes.col(2);
  return frame;
}

Result<NormalizedMesh> normalize_mesh(const Mesh& mesh, ScaleMode mode) {
  const double area = surface_area(mesh);
  if (!(area > 0.0) || !std::isfinite(area)) {
    return Status(ErrorCode::kDegenerateInput, "cannot normalize a mesh of zero or non-finite area");
  }
  NormalizedMesh out;
  out.translation = -surface_centroid(mesh);
  out.mesh = mesh;
  out.mesh.positions.rowwise() += out.translation.transpose();
  if (mode == ScaleMode::kUnitArea) {
    out.scale = 1.0 / std::sqrt(area);
  } else {
    const double r = bounding_sphere(out.mesh).radius;
    if (!(r > 0.0)) return Status(ErrorCode::kDegenerateInput, "bounding sphere has zero radius");
    out.scale = 1.0 / r;
  }
  out.mesh.positions *= out.scale;
  return out;
}

}  // namespace turnstyle
