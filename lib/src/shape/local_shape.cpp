#include "turnstyle/shape/local_shape.h"

#include <Eigen/Dense>
#include <cmath>

namespace turnstyle {

Curvatures fit_curvatures(const Patch& patch, const Eigen::Vector3d& base) {
  Curvatures out;
  const Eigen::Index n = patch.points.rows();
  if (n < 8) return out;
  const Eigen::RowVector3d mean = patch.points.colwise().mean();
  const Eigen::Matrix<double, Eigen::Dynamic, 3> centred = patch.points.rowwise() - mean;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(centred.transpose() * centred / static_cast<double>(n));
  Eigen::Vector3d w = eig.eigenvectors().col(0);
  if (w.dot(patch.normals.colwise().sum().transpose()) < 0) w = -w;
  const Eigen::Vector3d u = eig.eigenvectors().col(2);
  const Eigen::Vector3d v = w.cross(u);
  // Scale coordinates by the patch size for conditioning.
  const double scale = std::sqrt(std::max(eig.eigenvalues()(2), 1e-300));
  // Degree-4 jet when the patch has points enough (the quartic terms absorb the bias a pure
  // quadric shows on curved patches, Cazals & Pouget 2005), else a quadric.
  const int degree = n >= 30 ? 4 : 2;
  const int terms = (degree + 1) * (degree + 2) / 2;
  Eigen::MatrixXd A(n, terms);
  Eigen::VectorXd rhs(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Vector3d q = (patch.points.row(i).transpose() - base) / scale;
    const double x = q.dot(u), y = q.dot(v);
    double xp[5] = {1, x, 0, 0, 0}, yp[5] = {1, y, 0, 0, 0};  // powers by products (std::pow was a sixth of the time)
    for (int d = 2; d <= degree; ++d) {
      xp[d] = xp[d - 1] * x;
      yp[d] = yp[d - 1] * y;
    }
    int t = 0;
    for (int d = 0; d <= degree; ++d) {
      for (int j = 0; j <= d; ++j) A(i, t++) = xp[d - j] * yp[j];
    }
    rhs(i) = q.dot(w);
  }
  const Eigen::VectorXd c = A.colPivHouseholderQr().solve(rhs);
  if (!c.allFinite()) return out;
  // Graph z = f(x, y): first and second fundamental forms at the origin.
  // Terms in order 1, x, y, x², xy, y², …
  const double fx = c(1), fy = c(2), fxx = 2 * c(3), fxy = c(4), fyy = 2 * c(5);
  const double g = std::sqrt(1 + fx * fx + fy * fy);
  Eigen::Matrix2d I, II;
  I << 1 + fx * fx, fx * fy, fx * fy, 1 + fy * fy;
  II << fxx / g, fxy / g, fxy / g, fyy / g;
  // The principal curvatures are the eigenvalues of the shape operator I⁻¹ II, real (it is
  // self-adjoint in I's inner product): H ± √(H² − K), H its half trace, K its determinant.
  const Eigen::Matrix2d S = I.inverse() * II;
  const double h = 0.5 * S.trace(), spread = std::sqrt(std::max(h * h - S.determinant(), 0.0));
  // w points outward, so a convex surface curves towards −w: convex = positive.
  out.min = -(h + spread) / scale;
  out.max = -(h - spread) / scale;
  out.ok = std::isfinite(out.min) && std::isfinite(out.max);
  return out;
}

Eigen::Vector3d covariance_eigenvalues(const Patch& patch, double r) {
  const Eigen::Index n = patch.points.rows();
  if (n < 2 || !(r > 0)) return Eigen::Vector3d::Zero();
  const Eigen::RowVector3d mean = patch.points.colwise().mean();
  const Eigen::Matrix<double, Eigen::Dynamic, 3> centred = patch.points.rowwise() - mean;
  const Eigen::Matrix3d C = centred.transpose() * centred / static_cast<double>(n);
  const Eigen::Vector3d ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(C, Eigen::EigenvaluesOnly).eigenvalues();
  return Eigen::Vector3d(ev(2), ev(1), ev(0)) / (r * r);
}

}  // namespace turnstyle
