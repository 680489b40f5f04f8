// Diffusion on the surface from its eigenbasis (thesis §2.1.2, §5.4, §6.3.1): the Auto
// Diffusion Function, its normalized form, the heat kernel signature and heat-kernel rows.
#pragma once

#include <span>

#include <Eigen/Core>

#include "turnstyle/spectral.h"

namespace turnstyle {

/// §5.4's truncation: terms with exp(−t λᵢ/λ₁) < δ are dropped, so eigenpairs up to
/// λ₁ ln(1/δ) / t are needed. (The thesis prints the inequality the other way round; only
/// this reading makes the sum a truncation.)
inline constexpr double kAdfDelta = 0.01;
double adf_lambda_max(double lambda1, double t, double delta = kAdfDelta);

/// The first non-zero eigenvalue λ₁ (zero modes skipped). Error when the basis has none.
Result<double> first_nonzero_eigenvalue(const Eigenbasis& basis);

/// ADF_t(x) = Σ_{i ≥ 1} exp(−t λᵢ/λ₁) φᵢ(x)² (eq. 5.1), the constant φ₀ (and every zero mode)
/// left out as §5.4 does, truncated at δ. Error when the basis stops before the truncation
/// point (the sum would be silently short).
Result<Eigen::VectorXd> auto_diffusion(const Eigenbasis& basis, double t, double delta = kAdfDelta);

/// Normalized ADF of §6.3.1: K(x, x, t/λ₁) / Σᵢ exp(−t λᵢ/λ₁), sums from i = 0, so that
/// values are comparable across shapes and times; ∫ = 1 up to truncation.
Result<Eigen::VectorXd> normalized_auto_diffusion(const Eigenbasis& basis, double t, double delta = kAdfDelta);

/// HKS(x, t) = Σᵢ exp(−λᵢ t) φᵢ(x)² for each time (absolute times): #V by #times.
Eigen::MatrixXd heat_kernel_signature(const Eigenbasis& basis, std::span<const double> times);

/// Row K(x, ·, t) = Σᵢ exp(−λᵢ t) φᵢ(x) φᵢ(·).
Result<Eigen::VectorXd> heat_kernel_row(const Eigenbasis& basis, Eigen::Index x, double t);

/// Exactly the eigenpairs ADF_t needs: λ₁ from a small solve, then band mode up to
/// adf_lambda_max (at least zero_modes + 2 pairs).
Result<Eigenbasis> adf_eigenbasis(const SparseMatrix& L, const SparseMatrix& M, double t, double delta = kAdfDelta,
                                  const EigenOptions& options = {});

}  // namespace turnstyle
