// Local quantities of a surface patch (thesis §3.1, §7.4.2): principal curvatures by fitting
// a jet in the patch's PCA frame (after Cazals & Pouget 2005), and the
// covariance eigenvalues of the patch.
#pragma once

#include <Eigen/Core>

#include "turnstyle/mesh/neighborhood.h"

namespace turnstyle {

struct Curvatures {
  double min = 0.0;  ///< κ_min ≤ κ_max, in 1/length; positive where the surface is convex
  double max = 0.0;  ///< (bends away from its outward normal), e.g. 1/R on a sphere of radius R
  bool ok = false;   ///< false when the patch has too few points or a singular fit
};

/// Fits a height function w(u, v) — a degree-4 jet, or a quadric below 30 points — in the
/// PCA frame of `patch` with origin at `base` (w along the least-variance axis, oriented with
/// the mean sample normal) by least squares, and returns the principal curvatures of that
/// graph at u = v = 0 (eigenvalues of the shape operator I⁻¹ II).
Curvatures fit_curvatures(const Patch& patch, const Eigen::Vector3d& base);

/// Eigenvalues (descending) of the patch's covariance (1/N)Σ(x − x̄)(x − x̄)ᵀ divided by r²:
/// (1/4, 1/4, 0) for a flat disc of radius r.
Eigen::Vector3d covariance_eigenvalues(const Patch& patch, double r);

}  // namespace turnstyle
