// Diffusion on the surface from its eigenbasis (thesis §2.1.2, §5.4, §6.3.1): the Auto
// Diffusion Function, its normalized form, the heat kernel signature and heat-kernel rows.
#pragma once

#include <array>
#include <span>

#include <Eigen/Core>

#include "turnstyle/spectral/spectral.h"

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

/// Times of adf_signature, relative to 1/λ₁ (as §5.2's t), and its area quantiles per time.
inline constexpr std::array<double, 6> kAdfSignatureTimes = {0.05, 0.1, 0.2, 0.35, 0.6, 1.0};
inline constexpr int kAdfSignatureQuantiles = 10;
inline constexpr Eigen::Index kAdfSignatureSize = static_cast<Eigen::Index>(kAdfSignatureTimes.size()) * kAdfSignatureQuantiles;

/// The ADF's distribution over the surface, a signature of the whole shape (beyond the
/// thesis, which reads the ADF's extrema, §5.3): for each t of kAdfSignatureTimes, the
/// `vertex_area`-weighted quantiles at 5 %, 15 %, …, 95 % of ln(ADF_t(x) / mean ADF_t), with
/// ADF_t = Σ_{i ≥ 1} exp(−t λᵢ/λ₁) φᵢ² over the basis as it is (no §5.4 truncation: a fixed
/// spectral resolution, as ShapeDNA's count). Invariant to isometries (poses of one body),
/// scale and vertex order. kAdfSignatureSize values, time-major. Errors: no non-zero
/// eigenvalue, areas not one per vertex or not positive in sum, a non-finite ADF.
Result<Eigen::VectorXd> adf_signature(const Eigenbasis& basis, const Eigen::VectorXd& vertex_area);

/// Mean |aᵢ − bᵢ| over the common length (0 when either is empty).
double adf_signature_distance(const Eigen::VectorXd& a, const Eigen::VectorXd& b);

/// Exactly the eigenpairs ADF_t needs: λ₁ from a small solve, then band mode up to
/// adf_lambda_max (at least zero_modes + 2 pairs).
Result<Eigenbasis> adf_eigenbasis(const SparseMatrix& L, const SparseMatrix& M, double t, double delta = kAdfDelta,
                                  const EigenOptions& options = {});

}  // namespace turnstyle
