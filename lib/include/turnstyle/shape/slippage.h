// Slippage analysis of a surface patch (thesis §2.4; Gelfand & Guibas 2004): the 6 × 6
// matrix C = (1/N) Σ [p × n; n][p × n; n]ᵀ of the patch centred at its centroid and scaled to
// unit radius, its eigenvalues, the translational share of each eigenvector, and the
// slippable-motion class.
#pragma once

#include <Eigen/Core>

#include "turnstyle/mesh/neighborhood.h"

namespace turnstyle {

enum class SlippageClass { kNone, kSpherical, kPlanar, kCylindrical, kRevolved, kExtruded, kHelical };

/// "none", "spherical", "planar", "cylindrical", "revolved", "extruded", "helical".
const char* slippage_class_name(SlippageClass c) noexcept;

struct Slippage {
  Eigen::Matrix<double, 6, 1> eigenvalues = Eigen::Matrix<double, 6, 1>::Zero();  ///< ascending
  Eigen::Matrix<double, 6, 6> eigenvectors = Eigen::Matrix<double, 6, 6>::Identity();  ///< (ω, t) columns
  /// |t|² / (|ω|² + |t|²) of each eigenvector, in [0, 1].
  Eigen::Matrix<double, 6, 1> translational_share = Eigen::Matrix<double, 6, 1>::Zero();
  SlippageClass motion = SlippageClass::kNone;
  bool ok = false;
};

/// Relative threshold: an eigenvalue is a slippable motion when it is below
/// kSlippableRelative × the largest eigenvalue.
inline constexpr double kSlippableRelative = 6e-4;

/// Slippage of a patch sampled within radius r. Classification from the slippable subspace
/// N (eigenvectors of vanishing eigenvalues): k = dim N and the rank of its rotational parts
/// ω give spherical (k = 3, rank 3), planar (3, 1), cylindrical (2, 1), extruded (1, 0),
/// and for (1, 1) revolved or helical by the pitch |ω·t| / |ω|² (> 0.05: helical).
Slippage slippage(const Patch& patch, double r);

}  // namespace turnstyle
