// The smallest eigenpairs of the Laplace–Beltrami operator, L φ = λ M φ (thesis §2.1.1,
// §2.1.3), by shift-invert Lanczos on a sparse LDLᵀ factorization of L − σM (one fill-reducing
// order for every shift, ordering.h) — block Lanczos with multi-vector solves on large
// operators, Spectra's single-vector Lanczos on small ones and as the fallback — and "band"
// mode: every eigenpair below λ_max, computed in shifted windows (spectrum slicing) on both
// cores and checked for completeness by Sylvester inertia counts.
#pragma once

#include <cmath>
#include <concepts>
#include <cstdint>
#include <span>
#include <type_traits>
#include <vector>

#include <Eigen/Core>

#include "turnstyle/spectral/laplacian.h"

namespace turnstyle {

struct EigenOptions {
  int k = 50;                  ///< eigenpairs wanted (1 ≤ k < n)
  double sigma = NAN;          ///< single-shift mode shift; NaN: −0.1 · 4π / area, well below λ₁
  double tolerance = 1e-10;    ///< relative accuracy of the Ritz values (Spectra's tol)
  int max_iterations = 1000;   ///< restarts per window (single-vector Lanczos; block Lanczos does not restart)
  int ncv = 0;                 ///< single-vector Krylov dimension per window; 0: min(n, max(2·nev + 1, 20))
  std::uint64_t seed = 1;      ///< start vector
  unsigned threads = 0;        ///< windows solved in parallel (0 = hardware concurrency)
  int window = 24;             ///< eigenpairs per window in band mode (24 measured best at 50k, k = 200)
  int single_shift_up_to = 64; ///< k up to this uses one shift; larger k uses band mode
  bool block_lanczos = true;   ///< block shift-invert Lanczos (2 vectors a step) on large operators;
                               ///< false: Spectra's single-vector Lanczos everywhere
  /// Store the eigenvectors in single precision (Eigenbasis::vectors_f32): half the memory of
  /// the answer, entries rounded to ~6e-8 relative. Everything is computed in double; band
  /// mode rounds each window's vectors as it writes them, so no double copy of the answer
  /// exists (single-shift mode, k ≤ single_shift_up_to, forms them in double first).
  bool float_vectors = false;
};

/// Eigenpairs, ascending, with M-orthonormal eigenvectors (φᵢᵀ M φⱼ = δᵢⱼ).
struct Eigenbasis {
  static constexpr std::uint32_t kVersion = 1;
  Eigen::VectorXd values;
  Eigen::MatrixXd vectors;    ///< #V by k (empty when EigenOptions::float_vectors asked for vectors_f32)
  Eigen::MatrixXf vectors_f32;  ///< #V by k in single precision, or empty
  int zero_modes = 0;         ///< λ·area < 1e-6: one per connected component
  /// Every eigenvalue ≤ this is in the basis (checked by inertia counts): what a truncated
  /// sum such as the ADF may rely on.
  double complete_below = 0.0;
  struct Stats {
    int windows = 0;
    int factorizations = 0;
    std::int64_t solves = 0;  ///< applications of (L − σM)⁻¹
    std::int64_t computed = 0;  ///< eigenpairs found (band mode: all below its λ_max, ≥ k)
    double seconds = 0.0;
  } stats;

  Eigen::Index size() const { return values.size(); }
  /// Rows of the eigenvectors (#V), whichever precision holds them.
  Eigen::Index vertices() const { return vectors_f32.size() > 0 ? vectors_f32.rows() : vectors.rows(); }
  /// Eigenvector i (0 ≤ i < size(), unchecked like Eigen's col) in double, whichever
  /// precision holds it.
  Eigen::VectorXd vector(Eigen::Index i) const {
    return vectors_f32.size() > 0 ? Eigen::VectorXd(vectors_f32.col(i).cast<double>()) : Eigen::VectorXd(vectors.col(i));
  }
};

/// f(V) for the eigenvector matrix of `basis` (const or not), whichever precision
/// (EigenOptions::float_vectors) holds it: one generic body serves Eigen::MatrixXf and
/// Eigen::MatrixXd; f reads double through `.template cast<double>()`.
template <class Basis, class F>
  requires std::same_as<std::remove_const_t<Basis>, Eigenbasis>
auto with_vectors(Basis& basis, F&& f) {
  if (basis.vectors_f32.size() > 0) return f(basis.vectors_f32);
  return f(basis.vectors);
}

/// Number of eigenvalues of L φ = λ M φ below `lambda` (inertia of L − λM, Sylvester's law).
Result<std::int64_t> count_eigenvalues_below(const SparseMatrix& L, const SparseMatrix& M, double lambda);

/// The k smallest eigenpairs. k ≤ single_shift_up_to: one shift-invert Lanczos run at σ;
/// larger k: band mode up to a λ_max found by inertia counts, then the first k. Errors:
/// bad k (k < 1 or k ≥ n, or over `limits.max_eigenpairs`), a failed factorization, or
/// non-convergence (the message says how many converged).
Result<Eigenbasis> laplace_eigenpairs(const SparseMatrix& L, const SparseMatrix& M, const EigenOptions& options = {},
                                      const Limits& limits = {});

/// Every eigenpair with λ ≤ lambda_max (band mode): windows of ~options.window eigenpairs
/// whose shifts are placed by Weyl's law λ_k ≈ 4πk / area, each solved with its own
/// factorization; a window is accepted only when its eigenvalues reach past both of its
/// edges, and the total is checked against the inertia count at lambda_max.
Result<Eigenbasis> laplace_eigenpairs_below(const SparseMatrix& L, const SparseMatrix& M, double lambda_max,
                                            const EigenOptions& options = {}, const Limits& limits = {});

/// Cotan L and Voronoi M of `mesh`, then laplace_eigenpairs.
Result<Eigenbasis> mesh_eigenbasis(const Mesh& mesh, const EigenOptions& options = {}, MassKind mass = MassKind::kVoronoi);

/// Versioned binary form ("TSEB", version, n, k, values, vectors, CRC-32C) and its reader.
/// Single-precision vectors are written widened to double; the reader gives double vectors.
std::vector<std::uint8_t> serialize(const Eigenbasis& basis);
Result<Eigenbasis> deserialize_eigenbasis(std::span<const std::uint8_t> bytes, const Limits& limits = {});

}  // namespace turnstyle
