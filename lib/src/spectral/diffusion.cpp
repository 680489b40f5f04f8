#include "turnstyle/spectral/diffusion.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <string>
#include <vector>

namespace turnstyle {

double adf_lambda_max(double lambda1, double t, double delta) { return lambda1 * std::log(1.0 / delta) / t; }

Result<double> first_nonzero_eigenvalue(const Eigenbasis& basis) {
  if (basis.zero_modes >= basis.values.size()) return Status(ErrorCode::kInvalidArgument, "the eigenbasis has no non-zero eigenvalue");
  return basis.values(basis.zero_modes);
}

namespace {

/// Σ_{i ≥ first} exp(−t_j λᵢ) φᵢ² for each time t_j (absolute): #V by #times, one eigenvector
/// at a time (no squared copy of the basis).
Eigen::MatrixXd diffusion_diagonal(const Eigenbasis& basis, Eigen::Index first, std::span<const double> times) {
  Eigen::MatrixXd h = Eigen::MatrixXd::Zero(basis.vertices(), static_cast<Eigen::Index>(times.size()));
  with_vectors(basis, [&](const auto& V) {
    for (Eigen::Index i = first; i < basis.values.size(); ++i) {
      const auto squared = V.col(i).template cast<double>().cwiseAbs2();
      for (std::size_t j = 0; j < times.size(); ++j) {
        h.col(static_cast<Eigen::Index>(j)) += std::exp(-times[j] * std::max(basis.values(i), 0.0)) * squared;
      }
    }
  });
  return h;
}

Status check_truncation(const Eigenbasis& basis, double lambda1, double t, double delta) {
  if (!(t > 0) || !(delta > 0 && delta < 1)) return Status(ErrorCode::kInvalidArgument, "ADF needs t > 0 and 0 < δ < 1");
  const double needed = adf_lambda_max(lambda1, t, delta);
  // The basis must be known complete up to the truncation point (or hold the whole spectrum).
  if (basis.complete_below < needed * (1 - 1e-6) && basis.values.size() < basis.vertices()) {
    return Status(ErrorCode::kInvalidArgument, "the eigenbasis is complete up to λ = " + std::to_string(basis.complete_below) +
                                                   " but ADF at t = " + std::to_string(t) + " needs λ up to " + std::to_string(needed));
  }
  return Status();
}

}  // namespace

Result<Eigen::VectorXd> auto_diffusion(const Eigenbasis& basis, double t, double delta) {
  TS_ASSIGN_OR_RETURN(const double lambda1, first_nonzero_eigenvalue(basis));
  TS_RETURN_IF_ERROR(check_truncation(basis, lambda1, t, delta));
  return with_vectors(basis, [&](const auto& V) {
    Eigen::VectorXd adf = Eigen::VectorXd::Zero(V.rows());
    for (Eigen::Index i = basis.zero_modes; i < basis.values.size(); ++i) {
      const double w = std::exp(-t * basis.values(i) / lambda1);
      if (w < delta) break;
      adf += w * V.col(i).template cast<double>().cwiseAbs2();
    }
    return Result<Eigen::VectorXd>(std::move(adf));
  });
}

Result<Eigen::VectorXd> normalized_auto_diffusion(const Eigenbasis& basis, double t, double delta) {
  TS_ASSIGN_OR_RETURN(const double lambda1, first_nonzero_eigenvalue(basis));
  TS_RETURN_IF_ERROR(check_truncation(basis, lambda1, t, delta));
  return with_vectors(basis, [&](const auto& V) {
    Eigen::VectorXd k = Eigen::VectorXd::Zero(V.rows());
    double trace = 0.0;
    for (Eigen::Index i = 0; i < basis.values.size(); ++i) {
      const double w = std::exp(-t * std::max(basis.values(i), 0.0) / lambda1);
      if (w < delta) break;
      k += w * V.col(i).template cast<double>().cwiseAbs2();
      trace += w;
    }
    return Result<Eigen::VectorXd>(Eigen::VectorXd(k / trace));
  });
}

Result<Eigen::VectorXd> adf_signature(const Eigenbasis& basis, const Eigen::VectorXd& vertex_area) {
  TS_ASSIGN_OR_RETURN(const double lambda1, first_nonzero_eigenvalue(basis));
  const Eigen::Index n = basis.vertices();
  if (vertex_area.size() != n) return Status(ErrorCode::kInvalidArgument, "ADF signature: not one area per vertex");
  const double total = vertex_area.sum();
  if (!(total > 0) || !std::isfinite(total) || (vertex_area.array() < 0).any()) {
    return Status(ErrorCode::kInvalidArgument, "ADF signature: vertex areas must be non-negative with a positive sum");
  }
  std::array<double, kAdfSignatureTimes.size()> times{};
  for (std::size_t j = 0; j < times.size(); ++j) times[j] = kAdfSignatureTimes[j] / lambda1;
  const Eigen::MatrixXd adf = diffusion_diagonal(basis, basis.zero_modes, times);
  Eigen::VectorXd out(kAdfSignatureSize);
  std::vector<Eigen::Index> order(static_cast<std::size_t>(n));
  for (Eigen::Index j = 0; j < adf.cols(); ++j) {
    const auto column = adf.col(j);
    const double mean = vertex_area.dot(column) / total;
    if (!(mean > 0) || !std::isfinite(mean)) return Status(ErrorCode::kInvalidArgument, "ADF signature: the ADF is not finite and positive");
    std::iota(order.begin(), order.end(), Eigen::Index{0});
    std::sort(order.begin(), order.end(), [&](Eigen::Index a, Eigen::Index b) { return column(a) < column(b); });
    // Linear interpolation between the sorted values at their cumulative area shares.
    double below = 0.0, share = 0.0, previous = column(order[0]);
    std::size_t next = 0;
    for (int q = 0; q < kAdfSignatureQuantiles; ++q) {
      const double wanted = (q + 0.5) / kAdfSignatureQuantiles;
      double value = previous;
      while (next < order.size()) {
        const double here = column(order[next]);
        const double at = (share + vertex_area(order[next])) / total;
        if (at >= wanted) {
          value = (next == 0 || at <= below) ? here : previous + (here - previous) * (wanted - below) / (at - below);
          break;
        }
        share += vertex_area(order[next]);
        below = at, previous = here;
        ++next;
      }
      if (next == order.size()) value = previous;
      out(j * kAdfSignatureQuantiles + q) = std::log(std::max(value / mean, 1e-12));
    }
  }
  return out;
}

double adf_signature_distance(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  const Eigen::Index n = std::min(a.size(), b.size());
  if (n == 0) return 0.0;
  return (a.head(n) - b.head(n)).cwiseAbs().mean();
}

Eigen::MatrixXd heat_kernel_signature(const Eigenbasis& basis, std::span<const double> times) { return diffusion_diagonal(basis, 0, times); }

Result<Eigen::VectorXd> heat_kernel_row(const Eigenbasis& basis, Eigen::Index x, double t) {
  if (x < 0 || x >= basis.vertices()) return Status(ErrorCode::kInvalidArgument, "vertex out of range");
  if (!(t >= 0)) return Status(ErrorCode::kInvalidArgument, "t must be non-negative");
  // K(x, ·, t) = Σ_i e^{−t λ_i} φ_i(x) φ_i.
  return with_vectors(basis, [&](const auto& V) {
    Eigen::VectorXd row = Eigen::VectorXd::Zero(V.rows());
    for (Eigen::Index i = 0; i < basis.values.size(); ++i) {
      row += (std::exp(-t * std::max(basis.values(i), 0.0)) * static_cast<double>(V(x, i))) * V.col(i).template cast<double>();
    }
    return Result<Eigen::VectorXd>(std::move(row));
  });
}

Result<Eigenbasis> adf_eigenbasis(const SparseMatrix& L, const SparseMatrix& M, double t, double delta, const EigenOptions& options) {
  if (!(t > 0) || !(delta > 0 && delta < 1)) return Status(ErrorCode::kInvalidArgument, "ADF needs t > 0 and 0 < δ < 1");
  EigenOptions small = options;
  small.k = std::min<int>(static_cast<int>(L.rows()) - 1, 8);
  TS_ASSIGN_OR_RETURN(Eigenbasis first, laplace_eigenpairs(L, M, small));
  TS_ASSIGN_OR_RETURN(const double lambda1, first_nonzero_eigenvalue(first));
  const double lambda_max = adf_lambda_max(lambda1, t, delta);
  if (lambda_max <= first.complete_below) return first;
  return laplace_eigenpairs_below(L, M, lambda_max, options);
}

}  // namespace turnstyle
