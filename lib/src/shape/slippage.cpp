#include "turnstyle/shape/slippage.h"

#include <Eigen/Dense>
#include <cmath>

namespace turnstyle {

const char* slippage_class_name(SlippageClass c) noexcept {
  switch (c) {
    case SlippageClass::kNone: return "none";
    case SlippageClass::kSpherical: return "spherical";
    case SlippageClass::kPlanar: return "planar";
    case SlippageClass::kCylindrical: return "cylindrical";
    case SlippageClass::kRevolved: return "revolved";
    case SlippageClass::kExtruded: return "extruded";
    case SlippageClass::kHelical: return "helical";
  }
  return "none";
}

Slippage slippage(const Patch& patch, double r) {
  Slippage out;
  const Eigen::Index n = patch.points.rows();
  if (n < 6 || !(r > 0)) return out;
  const Eigen::RowVector3d centre = patch.points.colwise().mean();
  Eigen::Matrix<double, 6, 6> C = Eigen::Matrix<double, 6, 6>::Zero();
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Vector3d p = (patch.points.row(i) - centre).transpose() / r;
    const Eigen::Vector3d nn = patch.normals.row(i).transpose();
    Eigen::Matrix<double, 6, 1> g;
    g << p.cross(nn), nn;
    C += g * g.transpose();
  }
  C /= static_cast<double>(n);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eig(C);
  out.eigenvalues = eig.eigenvalues().cwiseMax(0.0);
  out.eigenvectors = eig.eigenvectors();
  for (int i = 0; i < 6; ++i) out.translational_share(i) = out.eigenvectors.col(i).tail<3>().squaredNorm();
  out.ok = out.eigenvalues.allFinite();
  // Slippable subspace.
  const double lmax = out.eigenvalues(5);
  int k = 0;
  while (k < 6 && out.eigenvalues(k) <= kSlippableRelative * lmax) ++k;
  if (k == 0 || k > 3) return out;
  const Eigen::MatrixXd N = out.eigenvectors.leftCols(k);
  const Eigen::VectorXd sv = Eigen::JacobiSVD<Eigen::MatrixXd>(N.topRows(3)).singularValues();
  int rot_rank = 0;
  for (int i = 0; i < sv.size(); ++i) rot_rank += sv(i) > 0.3;
  if (k == 3 && rot_rank == 3) out.motion = SlippageClass::kSpherical;
  else if (k == 3 && rot_rank == 1) out.motion = SlippageClass::kPlanar;
  else if (k == 2 && rot_rank == 1) out.motion = SlippageClass::kCylindrical;
  else if (k == 1 && rot_rank == 0) out.motion = SlippageClass::kExtruded;
  else if (k == 1) {
    const Eigen::Vector3d w = N.col(0).head<3>(), t = N.col(0).tail<3>();
    const double pitch = std::abs(w.dot(t)) / w.squaredNorm();
    out.motion = pitch > 0.05 ? SlippageClass::kHelical : SlippageClass::kRevolved;
  }
  return out;
}

}  // namespace turnstyle
