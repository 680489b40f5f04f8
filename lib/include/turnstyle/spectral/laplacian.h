// Discrete Laplace–Beltrami operators on triangle meshes (thesis §2.1.3): the cotangent
// stiffness matrix and the lumped mass matrices, for the generalized problem L φ = λ M φ.
#pragma once

#include <cstdint>

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include "turnstyle/mesh/mesh.h"

namespace turnstyle {

using SparseMatrix = Eigen::SparseMatrix<double>;

/// A triangle whose cotangents would exceed ±kCotangentBound (an angle closer to 0° or 180° than
/// ~0.06°) has all three scaled down together, so that L stays positive semi-definite.
inline constexpr double kCotangentBound = 1e3;

struct CotanLaplacian {
  /// #V by #V, symmetric positive semi-definite, rows sum to zero:
  /// L_ij = −(cot α_ij + cot β_ij)/2 for an edge ij (one term on a boundary edge),
  /// L_ii = −Σ_j L_ij. So fᵀLf = ∫|∇f|² for piecewise-linear f (the sign convention of −Δ).
  SparseMatrix L;
  std::int64_t clamped_cotangents = 0;  ///< how many triangles were scaled down to ±kCotangentBound
};

/// Cotangent stiffness matrix. Error for a mesh that fails check_mesh.
Result<CotanLaplacian> cotan_laplacian(const Mesh& mesh);

enum class MassKind {
  kBarycentric,  ///< a third of every incident triangle's area
  kVoronoi,      ///< mixed Voronoi areas (Meyer et al. 2003): circumcentric dual cells, with
                 ///< the obtuse-triangle rule (half the area to the obtuse corner, a quarter
                 ///< to the others) that thesis §2.1.3 describes
};

/// Diagonal mass matrix (#V by #V); its trace is the surface area. A vertex in no triangle
/// gets mass 0 (callers repair such meshes first).
Result<SparseMatrix> mass_matrix(const Mesh& mesh, MassKind kind = MassKind::kVoronoi);

}  // namespace turnstyle
