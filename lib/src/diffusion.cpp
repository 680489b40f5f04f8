#include "turnstyle/diffusion.h"

#include <cmath>
#include <string>

namespace turnstyle {

double adf_lambda_max(double lambda1, double t, double delta) { return lambda1 * std::log(1.0 / delta) / t; }

Result<double> first_nonzero_eigenvalue(const Eigenbasis& basis) {
  if (basis.zero_modes >= basis.values.size()) return Status(ErrorCode::kInvalidArgument, "the eigenbasis has no non-zero eigenvalue");
  return basis.values(basis.zero_modes);
}

namespace {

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

Eigen::MatrixXd heat_kernel_signature(const Eigenbasis& basis, std::span<const double> times) {
  // One eigenvector at a time (no squared copy of the basis): h(·, j) = Σ_i e^{−t_j λ_i} φ_i².
  Eigen::MatrixXd h = Eigen::MatrixXd::Zero(basis.vertices(), static_cast<Eigen::Index>(times.size()));
  with_vectors(basis, [&](const auto& V) {
    for (Eigen::Index i = 0; i < basis.values.size(); ++i) {
      const auto squared = V.col(i).template cast<double>().cwiseAbs2();
      for (std::size_t j = 0; j < times.size(); ++j) {
        h.col(static_cast<Eigen::Index>(j)) += std::exp(-times[j] * std::max(basis.values(i), 0.0)) * squared;
      }
    }
  });
  return h;
}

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
