#include "turnstyle/spectral/spectral.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <atomic>
#include <bit>
#include <chrono>
#include <cstring>
#include <limits>
#include <mutex>
#include <numbers>
#include <numeric>
#include <span>
#include <thread>
#include <type_traits>

#include <Spectra/SymGEigsShiftSolver.h>

#include "turnstyle/base/checksum.h"
#include "turnstyle/base/parallel.h"
#include "turnstyle/base/random.h"
#include "turnstyle/mesh/topology.h"
#include "turnstyle/spectral/ordering.h"
#include "turnstyle/spectral/sparse_ldlt.h"

namespace turnstyle {
namespace {

/// L and M in the elimination order shared by every factorization of L − σM (eigenvectors
/// are computed in this order and permuted back by `restore_order`), L's and M's values laid
/// out on the pattern of L − σM (so a shift only computes values), and the symbolic analysis
/// of that pattern, done once and shared by every factorization's owner.
struct OrderedOperators {
  OrderedOperators() = default;
  // Eigen 3.4's SparseMatrix has no move constructor: moving the operators out of a Result
  // would copy them (and keep the moved-from copies alive); swapping moves them.
  OrderedOperators(OrderedOperators&& o) noexcept
      : new_of_old(std::move(o.new_of_old)), l_values(std::move(o.l_values)), m_values(std::move(o.m_values)), analysis(std::move(o.analysis)) {
    L.swap(o.L);
    M.swap(o.M);
  }
  SparseMatrix L, M;
  std::vector<int> new_of_old;
  Eigen::VectorXd l_values, m_values;  // L − σM's values on the analyzed pattern: l_values − σ·m_values
  SupernodalLdlt analysis;             // of the pattern of L − σM (the union of L's and M's)
};

/// A's values on the pattern of `pattern` (which holds every entry of A), zeros elsewhere.
Eigen::VectorXd values_on(const SparseMatrix& pattern, const SparseMatrix& A) {
  Eigen::VectorXd v = Eigen::VectorXd::Zero(pattern.nonZeros());
  for (int j = 0; j < pattern.outerSize(); ++j) {
    SparseMatrix::InnerIterator a(A, j);
    for (int p = pattern.outerIndexPtr()[j]; p < pattern.outerIndexPtr()[j + 1]; ++p) {
      while (a && a.row() < pattern.innerIndexPtr()[p]) ++a;
      if (a && a.row() == pattern.innerIndexPtr()[p]) v(p) = a.value();
    }
  }
  return v;
}

/// (L and M passed check_operators: square, one size.)
Result<OrderedOperators> order_operators(const SparseMatrix& L, const SparseMatrix& M, unsigned threads) {
  OrderedOperators o;
  TS_ASSIGN_OR_RETURN(o.new_of_old, fill_reducing_order(L, threads));
  TS_ASSIGN_OR_RETURN(o.L, permute_symmetric(L, o.new_of_old));
  TS_ASSIGN_OR_RETURN(o.M, permute_symmetric(M, o.new_of_old));
  SparseMatrix shifted = o.L - o.M;  // the union of both patterns
  shifted.makeCompressed();
  o.l_values = values_on(shifted, o.L);
  o.m_values = values_on(shifted, o.M);
  TS_RETURN_IF_ERROR(o.analysis.analyze(shifted));
  return o;
}

/// Rows of `vectors` (double or float) from the elimination order back to the vertex order,
/// a column at a time.
template <class Matrix>
void restore_order(Matrix& vectors, const std::vector<int>& new_of_old) {
  std::vector<typename Matrix::Scalar> column(static_cast<std::size_t>(vectors.rows()));
  for (Eigen::Index c = 0; c < vectors.cols(); ++c) {
    std::copy(vectors.col(c).data(), vectors.col(c).data() + vectors.rows(), column.begin());
    for (Eigen::Index i = 0; i < vectors.rows(); ++i) vectors(i, c) = column[static_cast<std::size_t>(new_of_old[static_cast<std::size_t>(i)])];
  }
}

/// Right-hand sides per block solve in block Lanczos. A block solve costs per vector 0.5×
/// (2 vectors), 0.36× (8) of a single one at 100k vertices, but larger blocks need more
/// vectors to converge (Krylov degree m/b): at 50k, k = 200, blocks of 2 took 818 solves,
/// 3 took 975, 4 took 1124, 8 took 1624; 2 was fastest.
constexpr int kBlock = 2;
/// Below this many vertices the single-vector solver is as fast and block Lanczos's size bound
/// (a Krylov space of at most n/2) gets in the way.
constexpr Eigen::Index kBlockLanczosMinRows = 4000;
using BlockRows = Eigen::Matrix<double, Eigen::Dynamic, kBlock, Eigen::RowMajor>;

/// y = (L − σM)⁻¹ x through the supernodal LDLᵀ; records a failed factorization instead of
/// throwing (Spectra's operator interface has no error channel).
class ShiftInvertOp {
 public:
  using Scalar = double;
  explicit ShiftInvertOp(const OrderedOperators& op) : op_(op), ldlt_(op.analysis) {}
  Eigen::Index rows() const { return op_.L.rows(); }
  Eigen::Index cols() const { return op_.L.cols(); }
  void set_shift(double sigma) {
    shifted_ = op_.l_values - sigma * op_.m_values;
    ok_ = ldlt_.factorize(std::span<const double>(shifted_.data(), static_cast<std::size_t>(shifted_.size()))).ok();
  }
  void perform_op(const double* x, double* y) const {
    ++solves_;
    Eigen::Map<RowMajorMatrix> out(y, rows(), 1);
    out = Eigen::Map<const RowMajorMatrix>(x, rows(), 1);
    if (!ok_ || !ldlt_.solve(out).ok()) out.setZero();
  }
  /// X ← (L − σM)⁻¹ X for a block of kBlock right-hand sides stored row by row, so each
  /// pass over the factor serves the whole block. (Only called after a successful set_shift.)
  void solve_block(BlockRows& X) const {
    solves_ += kBlock;
    Eigen::Map<RowMajorMatrix> rows_of(X.data(), X.rows(), kBlock);
    if (!ok_ || !ldlt_.solve(rows_of).ok()) X.setZero();
  }
  bool ok() const { return ok_; }
  const SparseMatrix& stiffness() const { return op_.L; }
  const SparseMatrix& mass() const { return op_.M; }
  std::int64_t solves() const { return solves_; }
  std::int64_t negative_pivots() const { return ok_ ? ldlt_.negative_pivots() : -1; }

 private:
  const OrderedOperators& op_;
  Eigen::VectorXd shifted_;  // L − σM's values for the current σ
  SupernodalLdlt ldlt_;
  bool ok_ = false;
  mutable std::int64_t solves_ = 0;
};

/// y = M x for the diagonal mass matrix.
class DiagonalOp {
 public:
  using Scalar = double;
  explicit DiagonalOp(const SparseMatrix& M) : d_(M.diagonal()) {}
  Eigen::Index rows() const { return d_.size(); }
  Eigen::Index cols() const { return d_.size(); }
  void perform_op(const double* x, double* y) const {
    Eigen::Map<Eigen::VectorXd>(y, rows()) = d_.cwiseProduct(Eigen::Map<const Eigen::VectorXd>(x, rows()));
  }

 private:
  Eigen::VectorXd d_;
};

/// What one worker reuses from window to window: the factorization's storage and the Krylov
/// basis (at 100k vertices a 46 MB factor and ~65 MB of touched basis per window; allocating
/// them afresh cost 9 % of the run in page faults).
struct WindowWorkspace {
  explicit WindowWorkspace(const OrderedOperators& o) : op(o) {}
  ShiftInvertOp op;
  Eigen::MatrixXd basis;
};

/// The eigenpairs one shifted window found, nearest σ first. Block Lanczos leaves the vectors
/// implicit — the workspace's basis times `coefficients` — so that a band window forms only
/// the ones it keeps, in place in the answer; single-vector Lanczos gives them explicitly.
struct WindowPairs {
  Eigen::VectorXd values;
  Eigen::MatrixXd vectors;       // n × nev, or empty: implicit
  Eigen::MatrixXd coefficients;  // used × nev: vectors = basis.leftCols(used) · coefficients
  std::int64_t solves = 0;
  std::int64_t below_sigma = 0;  // the inertia count at σ
};

/// Rows per piece when implicit vectors are formed into single precision: the double piece
/// (rows × kept) stays small while the basis is still read once.
constexpr Eigen::Index kFormRows = 2048;

/// dest ← the eigenvectors of pairs `which` (valid until the workspace solves again), in
/// dest's precision: double, or float rounded from double a piece of rows at a time.
template <class Scalar>
void form_vectors(const WindowPairs& p, const WindowWorkspace& ws, std::span<const Eigen::Index> which,
                  Eigen::Ref<Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>> dest) {
  if (p.vectors.size() > 0) {
    for (std::size_t i = 0; i < which.size(); ++i) dest.col(static_cast<Eigen::Index>(i)) = p.vectors.col(which[i]).template cast<Scalar>();
    return;
  }
  Eigen::MatrixXd Y(p.coefficients.rows(), static_cast<Eigen::Index>(which.size()));
  for (std::size_t i = 0; i < which.size(); ++i) Y.col(static_cast<Eigen::Index>(i)) = p.coefficients.col(which[i]);
  const auto V = ws.basis.leftCols(p.coefficients.rows());
  if constexpr (std::is_same_v<Scalar, double>) {
    dest.noalias() = V * Y;
  } else {
    Eigen::MatrixXd piece;
    for (Eigen::Index r0 = 0; r0 < dest.rows(); r0 += kFormRows) {
      const Eigen::Index rows = std::min(kFormRows, dest.rows() - r0);
      piece.noalias() = V.middleRows(r0, rows) * Y;
      dest.middleRows(r0, rows) = piece.cast<Scalar>();
    }
  }
}

Status check_operators(const SparseMatrix& L, const SparseMatrix& M) {
  if (L.rows() != L.cols() || M.rows() != L.rows() || M.cols() != L.cols()) {
    return Status(ErrorCode::kInvalidArgument, "L and M must be square and of one size");
  }
  if (L.rows() < 3) return Status(ErrorCode::kInvalidArgument, "the operator has fewer than 3 rows");
  const Eigen::VectorXd d = M.diagonal();
  if (!(d.minCoeff() > 0) || !d.allFinite()) {
    return Status(ErrorCode::kDegenerateInput, "the mass matrix has a non-positive or non-finite entry (isolated vertex?)");
  }
  for (int k = 0; k < L.outerSize(); ++k) {
    for (SparseMatrix::InnerIterator it(L, k); it; ++it) {
      if (!std::isfinite(it.value())) return Status(ErrorCode::kDegenerateInput, "L has a non-finite entry");
    }
  }
  return Status();
}

double area_of(const SparseMatrix& M) { return M.diagonal().sum(); }

/// Rows per chunk in the basis products: a chunk of a kBlock-column block (32 KB) stays in
/// L1 while the basis streams past it once.
constexpr Eigen::Index kRowChunk = 2048;

/// C = Vᵀ W over the first `used` columns of V, in one pass over V. (Eigen's GEMM with a
/// two-column right side spent more time packing V than multiplying: 14 % of the run.)
void basis_transpose_times(const Eigen::MatrixXd& V, Eigen::Index used, const Eigen::MatrixXd& W, Eigen::MatrixXd& C) {
  C.setZero(used, kBlock);
  const Eigen::Index n = V.rows();
  for (Eigen::Index r0 = 0; r0 < n; r0 += kRowChunk) {
    const Eigen::Index r1 = std::min(n, r0 + kRowChunk);
    for (Eigen::Index j = 0; j < used; ++j) {
      for (int c = 0; c < kBlock; ++c) C(j, c) += V.col(j).segment(r0, r1 - r0).dot(W.col(c).segment(r0, r1 - r0));
    }
  }
}

/// W −= V C over the first `used` columns of V, in one pass over V.
void subtract_basis_times(const Eigen::MatrixXd& V, Eigen::Index used, const Eigen::MatrixXd& C, Eigen::MatrixXd& W) {
  const Eigen::Index n = V.rows();
  for (Eigen::Index r0 = 0; r0 < n; r0 += kRowChunk) {
    const Eigen::Index r1 = std::min(n, r0 + kRowChunk);
    for (Eigen::Index j = 0; j < used; ++j) {
      for (int c = 0; c < kBlock; ++c) W.col(c).segment(r0, r1 - r0) -= C(j, c) * V.col(j).segment(r0, r1 - r0);
    }
  }
}

/// M-orthonormalizes the columns of W in place by Cholesky QR, twice (W = Q R with
/// QᵀMQ = I); false when W is numerically rank deficient (the block Krylov space broke down).
bool m_orthonormalize(Eigen::Ref<Eigen::MatrixXd> W, const Eigen::VectorXd& m, Eigen::MatrixXd& R) {
  R = Eigen::MatrixXd::Identity(W.cols(), W.cols());
  for (int pass = 0; pass < 2; ++pass) {
    const Eigen::MatrixXd G = W.transpose() * m.asDiagonal() * W;
    Eigen::LLT<Eigen::MatrixXd> llt(G);
    if (llt.info() != Eigen::Success) return false;
    const Eigen::MatrixXd U = llt.matrixU();
    if (!(U.diagonal().minCoeff() > 1e-7 * U.diagonal().maxCoeff())) return false;
    W = llt.matrixU().solve<Eigen::OnTheRight>(W);  // W U⁻¹
    R = U * R;
  }
  return true;
}

/// The `nev` eigenpairs nearest σ by block shift-invert Lanczos in the M inner product
/// (kBlock vectors per step, the block three-term recurrence plus one full reorthogonalization
/// pass over the whole basis, Rayleigh–Ritz on the symmetrized projection), growing the Krylov
/// space until every Ritz pair within `needed_within` of σ has ‖(L − σM)⁻¹Mx − θx‖_M ≤ tol·|θ|
/// (a band window keeps only those; its inertia counts catch one that has not appeared yet).
/// Block solves and whole-block orthogonalization instead of one vector at a time: the
/// algorithmic change the single-vector stack lacks (BENCHMARKING.md); no restarts, so the
/// space only grows (bounded by 5·nev + 16 vectors). Not converged within the size bound, or a breakdown, is an
/// error the caller answers with the single-vector solver.
Result<WindowPairs> block_lanczos_window(WindowWorkspace& ws, double sigma, int nev, double needed_within, const EigenOptions& o) {
  ShiftInvertOp& op = ws.op;
  const Eigen::Index n = op.rows();
  const Eigen::VectorXd m = op.mass().diagonal();
  const int max_steps = static_cast<int>(std::min<Eigen::Index>(n / (2 * kBlock), (5 * nev) / kBlock + 8));
  if (max_steps * kBlock < nev + kBlock) return Status(ErrorCode::kInvalidArgument, "block Lanczos: operator too small");
  op.set_shift(sigma);
  if (!op.ok()) return Status(ErrorCode::kNumericalFailure, "factorization of L − σM failed at σ = " + std::to_string(sigma));
  const std::int64_t solves_before = op.solves();
  WindowPairs out;
  try {
    const Eigen::Index capacity = static_cast<Eigen::Index>(max_steps + 1) * kBlock;
    if (ws.basis.rows() != n || ws.basis.cols() < capacity) ws.basis.resize(n, capacity);
    Eigen::MatrixXd& V = ws.basis;
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(capacity, capacity);
    Rng rng(o.seed ^ std::bit_cast<std::uint64_t>(sigma));
    for (Eigen::Index c = 0; c < kBlock; ++c) {
      for (Eigen::Index i = 0; i < n; ++i) V(i, c) = rng.uniform(-1.0, 1.0);
    }
    Eigen::MatrixXd R;
    if (!m_orthonormalize(V.leftCols(kBlock), m, R)) return Status(ErrorCode::kNumericalFailure, "block Lanczos: bad start block");
    BlockRows X(n, kBlock);
    Eigen::MatrixXd W(n, kBlock), MW(n, kBlock), C;
    Eigen::MatrixXd R_previous;
    for (int step = 0; step < max_steps; ++step) {
      const Eigen::Index at = static_cast<Eigen::Index>(step) * kBlock, used = at + kBlock;
      X = m.asDiagonal() * V.middleCols(at, kBlock);
      op.solve_block(X);
      W = X;
      // The block three-term recurrence, then one full pass against the whole basis for what
      // rounding left (coefficients near zero; the projection stays exact in H).
      C.noalias() = V.middleCols(at, kBlock).transpose() * (m.asDiagonal() * W);
      W.noalias() -= V.middleCols(at, kBlock) * C;
      H.block(at, at, kBlock, kBlock) += C;
      if (step > 0) {
        W.noalias() -= V.middleCols(at - kBlock, kBlock) * R_previous.transpose();
        H.block(at - kBlock, at, kBlock, kBlock) += R_previous.transpose();
      }
      MW = m.asDiagonal() * W;
      basis_transpose_times(V, used, MW, C);
      subtract_basis_times(V, used, C, W);
      H.block(0, at, used, kBlock) += C;
      if (!m_orthonormalize(W, m, R)) return Status(ErrorCode::kNotConverged, "block Lanczos: the Krylov space broke down");
      V.middleCols(used, kBlock) = W;
      H.block(used, at, kBlock, kBlock) = R;
      R_previous = R;
      if (used < nev + kBlock) continue;
      // Rayleigh–Ritz: T = VᵀM(L − σM)⁻¹MV, symmetric up to rounding.
      const Eigen::MatrixXd T = 0.5 * (H.topLeftCorner(used, used) + H.topLeftCorner(used, used).transpose());
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> ritz(T);
      if (ritz.info() != Eigen::Success) return Status(ErrorCode::kNumericalFailure, "block Lanczos: Ritz problem failed");
      std::vector<Eigen::Index> order(static_cast<std::size_t>(used));
      for (Eigen::Index i = 0; i < used; ++i) order[static_cast<std::size_t>(i)] = i;
      std::sort(order.begin(), order.end(),
                [&](Eigen::Index a, Eigen::Index b) { return std::abs(ritz.eigenvalues()(a)) > std::abs(ritz.eigenvalues()(b)); });
      // ‖T x − θ x‖_M for x = V y is ‖R · (last block of y)‖. Wanted: the Ritz values within
      // `needed_within` of σ (with a margin), and one beyond it so the window's reach shows.
      bool converged = std::isinf(needed_within) ||
                       std::abs(1.0 / ritz.eigenvalues()(order[static_cast<std::size_t>(nev - 1)])) > needed_within;
      for (int i = 0; i < nev && converged; ++i) {
        const Eigen::Index c = order[static_cast<std::size_t>(i)];
        const double theta = ritz.eigenvalues()(c);
        if (std::abs(1.0 / theta) > 1.15 * needed_within) break;
        converged = (R * ritz.eigenvectors().col(c).tail(kBlock)).norm() <= o.tolerance * std::abs(theta);
      }
      if (!converged) continue;
      out.coefficients.resize(used, nev);
      out.values.resize(nev);
      for (int i = 0; i < nev; ++i) {
        const Eigen::Index c = order[static_cast<std::size_t>(i)];
        out.coefficients.col(i) = ritz.eigenvectors().col(c);
        out.values(i) = sigma + 1.0 / ritz.eigenvalues()(c);
      }
      out.solves = op.solves() - solves_before;
      out.below_sigma = op.negative_pivots();
      return out;
    }
  } catch (const std::bad_alloc&) {
    return Status(ErrorCode::kLimitExceeded, "eigensolver ran out of memory");
  }
  return Status(ErrorCode::kNotConverged, "block Lanczos did not converge within its Krylov size bound");
}

/// One shift-invert Lanczos run: the `nev` eigenpairs nearest σ.
Result<WindowPairs> spectra_window(WindowWorkspace& ws, double sigma, int nev, const EigenOptions& o) {
  ShiftInvertOp& op = ws.op;
  const std::int64_t solves_before = op.solves();
  const Eigen::Index n = op.rows();
  if (nev < 1 || nev >= n) return Status(ErrorCode::kInvalidArgument, "nev must be in [1, n)");
  const int ncv = static_cast<int>(std::min<Eigen::Index>(n, o.ncv > 0 ? std::max(o.ncv, nev + 1) : std::max(2 * nev + 1, 20)));
  DiagonalOp bop(op.mass());
  WindowPairs out;
  try {
    Spectra::SymGEigsShiftSolver<ShiftInvertOp, DiagonalOp, Spectra::GEigsMode::ShiftInvert> solver(op, bop, nev, ncv, sigma);
    if (!op.ok()) {
      return Status(ErrorCode::kNumericalFailure, "factorization of L − σM failed at σ = " + std::to_string(sigma));
    }
    Rng rng(o.seed ^ std::bit_cast<std::uint64_t>(sigma));
    Eigen::VectorXd start(n);
    for (Eigen::Index i = 0; i < n; ++i) start(i) = rng.uniform(-1.0, 1.0);
    solver.init(start.data());
    const Eigen::Index converged = solver.compute(Spectra::SortRule::LargestMagn, o.max_iterations, o.tolerance,
                                                  Spectra::SortRule::SmallestAlge);
    if (solver.info() != Spectra::CompInfo::Successful) {
      return Status(ErrorCode::kNotConverged, "shift-invert Lanczos at σ = " + std::to_string(sigma) + ": " +
                                                  std::to_string(converged) + " of " + std::to_string(nev) +
                                                  " eigenpairs converged in " + std::to_string(o.max_iterations) + " restarts");
    }
    out.values = solver.eigenvalues();
    out.vectors = solver.eigenvectors();
  } catch (const std::bad_alloc&) {
    return Status(ErrorCode::kLimitExceeded, "eigensolver ran out of memory");
  } catch (const std::exception& e) {
    return Status(ErrorCode::kInternal, std::string("eigensolver: ") + e.what());
  }
  out.solves = op.solves() - solves_before;
  out.below_sigma = op.negative_pivots();
  return out;
}

/// The `nev` eigenpairs nearest σ: block Lanczos where the operator is large enough for it
/// to pay (and allowed), else — or if it fails — Spectra's single-vector Lanczos.
Result<WindowPairs> solve_window(WindowWorkspace& ws, double sigma, int nev, const EigenOptions& o, double needed_within = INFINITY) {
  Result<WindowPairs> r = Status(ErrorCode::kUnsupported, "block Lanczos not used");
  if (o.block_lanczos && ws.op.rows() >= kBlockLanczosMinRows) r = block_lanczos_window(ws, sigma, nev, needed_within, o);
  if (!r.ok() && r.status().code() != ErrorCode::kLimitExceeded) r = spectra_window(ws, sigma, nev, o);
  if (!r.ok()) return r;
  // λ = σ + 1/θ is accurate to tol·|λ − σ| absolutely: for a pair nearer 0 than σ (the zero
  // modes, seen from a band window's shift) the Rayleigh quotient is the better value
  // (200k vertices: λ₀ = −4e-8 from the window, ~1e-13 as xᵀLx / xᵀMx).
  Eigen::VectorXd x(ws.op.rows());
  for (Eigen::Index i = 0; i < r->values.size(); ++i) {
    if (std::abs(r->values(i)) < std::abs(r->values(i) - sigma)) {
      const Eigen::Index which[1] = {i};
      form_vectors<double>(*r, ws, which, x);
      r->values(i) = x.dot(ws.op.stiffness() * x) / x.dot(ws.op.mass() * x);
    }
  }
  return r;
}

/// Sorts ascending (columns moved in place, one spare column), re-M-orthonormalizes clusters
/// of (near-)equal eigenvalues, fixes signs; vectors of either precision, inner products in
/// double.
template <class Matrix>
void finish_columns(Eigen::VectorXd& values, Matrix& vectors, const Eigen::VectorXd& m) {
  using Scalar = typename Matrix::Scalar;
  const Eigen::Index k = values.size();
  std::vector<Eigen::Index> order(static_cast<std::size_t>(k));
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<Eigen::Index>(i);
  std::stable_sort(order.begin(), order.end(), [&](Eigen::Index a, Eigen::Index c) { return values(a) < values(c); });
  // Column i takes column order[i]: follow each cycle of the permutation.
  std::vector<bool> placed(static_cast<std::size_t>(k), false);
  // (A std::vector, not an Eigen vector: GCC 12's -Wuse-after-free misfires on the latter's
  // reallocation here when cross-compiling for aarch64.)
  std::vector<Scalar> spare(static_cast<std::size_t>(vectors.rows()));
  for (Eigen::Index start = 0; start < k; ++start) {
    if (placed[static_cast<std::size_t>(start)] || order[static_cast<std::size_t>(start)] == start) continue;
    std::copy(vectors.col(start).data(), vectors.col(start).data() + vectors.rows(), spare.begin());
    const double spare_value = values(start);
    Eigen::Index i = start;
    for (Eigen::Index from = order[static_cast<std::size_t>(i)]; from != start; i = from, from = order[static_cast<std::size_t>(i)]) {
      vectors.col(i) = vectors.col(from);
      values(i) = values(from);
      placed[static_cast<std::size_t>(i)] = true;
    }
    std::copy(spare.begin(), spare.end(), vectors.col(i).data());
    values(i) = spare_value;
    placed[static_cast<std::size_t>(i)] = true;
  }
  const double area = m.sum();
  auto m_dot = [&](Eigen::Index a, Eigen::Index c) {
    return vectors.col(a).template cast<double>().cwiseProduct(m).dot(vectors.col(c).template cast<double>());
  };
  // Modified Gram–Schmidt in the M inner product within each cluster.
  for (Eigen::Index i = 0; i < values.size();) {
    Eigen::Index j = i + 1;
    const double scale = std::max(std::abs(values(i)), 1e-6 / area);
    while (j < values.size() && values(j) - values(i) <= 1e-6 * scale) ++j;
    for (Eigen::Index a = i; a < j; ++a) {
      for (Eigen::Index c = i; c < a; ++c) vectors.col(a) -= static_cast<Scalar>(m_dot(c, a)) * vectors.col(c);
      vectors.col(a) /= static_cast<Scalar>(std::sqrt(m_dot(a, a)));
    }
    i = j;
  }
  // A deterministic sign: the largest-magnitude entry positive.
  for (Eigen::Index c = 0; c < vectors.cols(); ++c) {
    Eigen::Index arg = 0;
    vectors.col(c).cwiseAbs().maxCoeff(&arg);
    if (vectors(arg, c) < 0) vectors.col(c) = -vectors.col(c);
  }
}

/// finish_columns on the vectors, then counts zero modes.
void finish(Eigenbasis& b, const SparseMatrix& M) {
  const Eigen::VectorXd m = M.diagonal();
  with_vectors(b, [&](auto& V) { finish_columns(b.values, V, m); });
  b.zero_modes = static_cast<int>((b.values.array() * m.sum() < 1e-6).count());
}

/// Inertia count on operators already in elimination order, through `inv` (its factorization storage reused).
Result<std::int64_t> count_below(ShiftInvertOp& inv, double lambda) {
  inv.set_shift(lambda);
  if (!inv.ok()) return Status(ErrorCode::kNumericalFailure, "factorization of L − λM failed at λ = " + std::to_string(lambda));
  return inv.negative_pivots();
}

}  // namespace

Result<std::int64_t> count_eigenvalues_below(const SparseMatrix& L, const SparseMatrix& M, double lambda) {
  TS_RETURN_IF_ERROR(check_operators(L, M));
  TS_ASSIGN_OR_RETURN(const OrderedOperators op, order_operators(L, M, 0));
  ShiftInvertOp inv(op);
  return count_below(inv, lambda);
}

namespace {

/// One window of band mode: the eigenpairs in [lo, hi) found around σ = (lo + hi) / 2.
struct BandWindow {
  Eigen::VectorXd values;  // the eigenvalues in [lo, hi), ascending
  std::int64_t solves = 0;
  int factorizations = 0;
  Status status;
  double sigma = 0;
  std::int64_t below_sigma = 0;  // inertia count at σ
  int boost = 0;                 // retries with a larger Krylov space
};

/// What every window of one band solve shares: the operators, the window edges, the
/// eigenpair count at lambda_max and the answer each window writes its vectors into.
struct BandSolve {
  const OrderedOperators& op;
  const EigenOptions& options;
  std::vector<double> edges;  // window w is [edges[w], edges[w + 1])
  std::int64_t total = 0;     // inertia count at lambda_max
  Eigen::Index kept = 0;      // positions ≥ kept are not written
  Eigenbasis& out;
  int windows() const { return static_cast<int>(edges.size()) - 1; }
};

/// Window edges by Weyl's law (eigenvalue density ~ area / 4π), so each holds ~window pairs.
/// Once there are windows for every worker, a multiple of the worker count, so that no worker
/// idles while another solves a last window alone (~1.6 s per window at 100k vertices).
std::vector<double> band_edges(double lambda_max, std::int64_t total, double area, int window, unsigned workers) {
  const double per_window = static_cast<double>(total) / std::max(8, window);
  const int windows = per_window < workers ? std::max(1, static_cast<int>(std::ceil(per_window)))
                                           : static_cast<int>(workers * std::lround(per_window / workers));
  std::vector<double> edges(static_cast<std::size_t>(windows + 1));
  for (int w = 0; w <= windows; ++w) edges[static_cast<std::size_t>(w)] = lambda_max * w / windows;
  edges.front() = -1.0 / area;  // below the zero modes
  return edges;
}

/// Solves window `w` and writes the vectors it keeps straight into the answer, at the positions
/// its inertia count gives them (pair i above σ is eigenpair below_σ + i), so no window holds a
/// copy of its vectors.
void solve_band_window(const BandSolve& band, int w, WindowWorkspace& ws, BandWindow& win) {
  const Eigen::Index rows = band.op.L.rows();
  const int windows = band.windows();
  const double lo = band.edges[static_cast<std::size_t>(w)], hi = band.edges[static_cast<std::size_t>(w + 1)];
  win.sigma = 0.5 * (lo + hi);
  win.status = Status();
  // Expected count in the window plus a margin; widen until the window's edges are covered.
  int nev = static_cast<int>(std::ceil((1.2 + 0.6 * win.boost) * static_cast<double>(band.total) / windows)) + 6;
  EigenOptions wo = band.options;
  // Block Lanczos with blocks of b finds at most b copies of an exactly multiple eigenvalue
  // (rounding aside); a window the inertia counts sent back is solved by restarted
  // single-vector Lanczos, which rounding lets find them all.
  if (win.boost > 0) wo.block_lanczos = false;
  for (int attempt = 0; attempt < 6; ++attempt) {
    nev = std::min<int>(nev, static_cast<int>(rows) - 1);
    if (win.boost > 0) wo.ncv = static_cast<int>(std::min<Eigen::Index>(rows, 3 * nev + 1));
    auto r = solve_window(ws, win.sigma, nev, wo, 0.5 * (hi - lo));
    if (!r.ok()) {
      win.status = r.status();
      return;
    }
    win.below_sigma = r->below_sigma;
    win.solves += r->solves;
    win.factorizations += 1;
    const double reach = (r->values.array() - win.sigma).abs().maxCoeff();
    if (reach < 0.5 * (hi - lo) && nev < rows - 1) {
      nev = static_cast<int>(nev * 1.6) + 4;
      continue;
    }
    // Keep the eigenpairs inside [lo, hi) (the last window also keeps λ = lambda_max).
    std::vector<Eigen::Index> in;
    for (Eigen::Index i = 0; i < r->values.size(); ++i) {
      const double v = r->values(i);
      if (v >= lo && (v < hi || (w == windows - 1 && v <= hi))) in.push_back(i);
    }
    std::sort(in.begin(), in.end(), [&](Eigen::Index a, Eigen::Index c) { return r->values(a) < r->values(c); });
    win.values.resize(static_cast<Eigen::Index>(in.size()));
    for (std::size_t i = 0; i < in.size(); ++i) win.values(static_cast<Eigen::Index>(i)) = r->values(in[i]);
    // Positions from the inertia count at σ; a window that missed a pair writes inside its own
    // range only and is solved again (windows_to_solve_again).
    const auto below = static_cast<Eigen::Index>((win.values.array() < win.sigma).count());
    const Eigen::Index start = win.below_sigma - below;
    const Eigen::Index begin = std::max<Eigen::Index>(start, 0), end = std::min<Eigen::Index>(start + win.values.size(), band.kept);
    if (end > begin) {
      const std::span<const Eigen::Index> which(in.data() + (begin - start), static_cast<std::size_t>(end - begin));
      if (band.options.float_vectors) {
        form_vectors<float>(*r, ws, which, band.out.vectors_f32.middleCols(begin, end - begin));
      } else {
        form_vectors<double>(*r, ws, which, band.out.vectors.middleCols(begin, end - begin));
      }
      band.out.values.segment(begin, end - begin) = win.values.segment(begin - start, end - begin);
    }
    return;
  }
  win.status = Status(ErrorCode::kNotConverged, "a band window could not cover its interval");
}

/// The windows in `todo` solved on `workers` threads, each with its own workspace.
void solve_band_windows(const BandSolve& band, const std::vector<int>& todo, unsigned workers, std::vector<BandWindow>& results) {
  std::atomic<std::size_t> next{0};
  auto worker = [&] {
    WindowWorkspace ws(band.op);
    for (std::size_t i = next++; i < todo.size(); i = next++) solve_band_window(band, todo[i], ws, results[static_cast<std::size_t>(todo[i])]);
  };
  const unsigned threads = std::min<unsigned>(static_cast<unsigned>(todo.size()), workers);
  std::vector<std::thread> pool;
  for (unsigned t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
}

/// Lanczos can miss copies of a multiple eigenvalue. The inertia count at every shift says how
/// many eigenvalues lie between consecutive shifts; the windows next to a segment that found
/// fewer are returned (their boost raised) to be solved again with a larger Krylov space.
std::vector<int> windows_to_solve_again(std::vector<BandWindow>& results, std::int64_t total) {
  const int windows = static_cast<int>(results.size());
  std::vector<double> found;
  for (const auto& r : results) {
    for (Eigen::Index i = 0; i < r.values.size(); ++i) found.push_back(r.values(i));
  }
  std::sort(found.begin(), found.end());
  auto found_below = [&](double x) { return static_cast<std::int64_t>(std::lower_bound(found.begin(), found.end(), x) - found.begin()); };
  std::vector<int> todo;
  for (int w = 0; w <= windows; ++w) {
    const std::int64_t want = w < windows ? results[static_cast<std::size_t>(w)].below_sigma : total;
    const std::int64_t got = w < windows ? found_below(results[static_cast<std::size_t>(w)].sigma) : static_cast<std::int64_t>(found.size());
    const std::int64_t want_prev = w > 0 ? results[static_cast<std::size_t>(w - 1)].below_sigma : 0;
    const std::int64_t got_prev = w > 0 ? found_below(results[static_cast<std::size_t>(w - 1)].sigma) : 0;
    if (want - want_prev == got - got_prev) continue;
    for (int v : {w - 1, w}) {
      if (v >= 0 && v < windows && (todo.empty() || todo.back() != v)) {
        ++results[static_cast<std::size_t>(v)].boost;
        todo.push_back(v);
      }
    }
  }
  return todo;
}

/// Band mode once the inertia count `total` at lambda_max is known: the smallest `keep` of
/// the `total` eigenpairs, still in elimination order and not yet `finish`ed.
Result<Eigenbasis> band_solve(const OrderedOperators& op, double lambda_max, std::int64_t total, std::int64_t keep,
                              const EigenOptions& o, const Limits& limits) {
  const double area = area_of(op.M);
  TS_RETURN_IF_ERROR(check_limit("eigenpairs below lambda_max", static_cast<std::uint64_t>(total), limits.max_eigenpairs));
  if (total >= op.L.rows()) return Status(ErrorCode::kInvalidArgument, "lambda_max lies above the whole spectrum");
  Eigenbasis out;
  const Eigen::Index kept = std::min<std::int64_t>(total, keep);
  try {
    if (o.float_vectors) {
      out.vectors_f32.resize(op.L.rows(), kept);
    } else {
      out.vectors.resize(op.L.rows(), kept);
    }
  } catch (const std::bad_alloc&) {
    return Status(ErrorCode::kLimitExceeded, "eigensolver ran out of memory for the eigenvectors");
  }
  out.values = Eigen::VectorXd::Constant(kept, std::numeric_limits<double>::quiet_NaN());
  if (total == 0) return out;
  const unsigned workers = worker_count(o.threads, static_cast<std::size_t>(total));
  const BandSolve band{op, o, band_edges(lambda_max, total, area, o.window, workers), total, kept, out};
  const int windows = band.windows();
  std::vector<BandWindow> results(static_cast<std::size_t>(windows));
  std::vector<int> todo(static_cast<std::size_t>(windows));
  for (int w = 0; w < windows; ++w) todo[static_cast<std::size_t>(w)] = w;
  for (int round = 0; round < 4 && !todo.empty(); ++round) {
    solve_band_windows(band, todo, workers, results);
    for (const auto& r : results) {
      if (!r.status.ok()) return r.status;
    }
    todo = windows_to_solve_again(results, total);
  }
  Eigen::Index count = 0;
  for (const auto& r : results) {
    count += r.values.size();
    out.stats.solves += r.solves;
    out.stats.factorizations += r.factorizations;
  }
  if (!todo.empty() || count != total) {
    return Status(ErrorCode::kNotConverged, "band mode found " + std::to_string(count) + " eigenpairs below λ_max but the inertia count is " +
                                                std::to_string(total));
  }
  if (!out.values.allFinite()) return Status(ErrorCode::kInternal, "band mode left an eigenpair position unwritten");
  out.stats.windows = windows;
  out.stats.computed = count;
  return out;
}

}  // namespace

namespace {

/// The null space of L is known exactly: one constant per connected component (of L's
/// pattern). When the solver found exactly that many zero modes, they become the
/// M-normalized component indicators (what the computed ones approximate to ~tol·|σ|; at 200k
/// vertices ‖Lφ₀‖ was 1e-8), their eigenvalues the Rayleigh quotients, and every other
/// eigenvector is M-orthogonalized against them.
template <class Matrix>
void exact_zero_columns(Eigen::VectorXd& values, Matrix& vectors, const SparseMatrix& L, const Eigen::VectorXd& m,
                        const std::vector<Eigen::Index>& component, Eigen::Index count) {
  using Scalar = typename Matrix::Scalar;
  const Eigen::Index n = L.rows();
  Eigen::VectorXd area = Eigen::VectorXd::Zero(count);
  for (Eigen::Index i = 0; i < n; ++i) area(component[static_cast<std::size_t>(i)]) += m(i);
  Eigen::VectorXd phi(n);
  for (Eigen::Index c = 0; c < count; ++c) {
    for (Eigen::Index i = 0; i < n; ++i) phi(i) = component[static_cast<std::size_t>(i)] == c ? 1.0 / std::sqrt(area(c)) : 0.0;
    values(c) = phi.dot(L * phi);
    vectors.col(c) = phi.cast<Scalar>();
  }
  Eigen::VectorXd mass_per_component(count);
  for (Eigen::Index col = count; col < vectors.cols(); ++col) {
    auto x = vectors.col(col);
    mass_per_component.setZero();
    for (Eigen::Index i = 0; i < n; ++i) mass_per_component(component[static_cast<std::size_t>(i)]) += m(i) * x(i);
    for (Eigen::Index i = 0; i < n; ++i) {
      const Eigen::Index c = component[static_cast<std::size_t>(i)];
      x(i) -= static_cast<Scalar>(mass_per_component(c) / area(c));
    }
    x /= static_cast<Scalar>(std::sqrt(x.template cast<double>().cwiseProduct(m).dot(x.template cast<double>())));
  }
}

/// The connected components of L's pattern, then exact_zero_columns on whichever precision
/// holds the vectors.
void exact_zero_modes(Eigenbasis& b, const SparseMatrix& L, const SparseMatrix& M) {
  if (b.zero_modes == 0) return;
  const Eigen::Index n = L.rows();
  UnionFind sets(static_cast<std::size_t>(n));
  for (Eigen::Index j = 0; j < L.outerSize(); ++j) {
    for (SparseMatrix::InnerIterator it(L, j); it; ++it) sets.unite(it.row(), j);
  }
  std::vector<Eigen::Index> component(static_cast<std::size_t>(n), -1), root_id(static_cast<std::size_t>(n), -1);
  Eigen::Index count = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    auto& id = root_id[static_cast<std::size_t>(sets.find(i))];
    if (id < 0) id = count++;
    component[static_cast<std::size_t>(i)] = id;
  }
  if (count != b.zero_modes) return;  // a near-zero eigenvalue that is not a component: leave it
  const Eigen::VectorXd m = M.diagonal();
  with_vectors(b, [&](auto& V) { exact_zero_columns(b.values, V, L, m, component, count); });
}

/// The eigenpairs back in vertex order, sorted, clusters orthonormalized, signs fixed, the
/// zero modes exact.
void to_vertex_order(Eigenbasis& b, const OrderedOperators& op, const SparseMatrix& L, const SparseMatrix& M) {
  with_vectors(b, [&](auto& V) { restore_order(V, op.new_of_old); });
  finish(b, M);
  exact_zero_modes(b, L, M);
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

Result<Eigenbasis> laplace_eigenpairs_below(const SparseMatrix& L, const SparseMatrix& M, double lambda_max,
                                            const EigenOptions& o, const Limits& limits) {
  TS_RETURN_IF_ERROR(check_operators(L, M));
  if (!(lambda_max > 0) || !std::isfinite(lambda_max)) return Status(ErrorCode::kInvalidArgument, "lambda_max must be positive");
  const auto t0 = std::chrono::steady_clock::now();
  TS_ASSIGN_OR_RETURN(const OrderedOperators op, order_operators(L, M, o.threads));
  std::int64_t total = 0;
  {
    ShiftInvertOp inv(op);
    TS_ASSIGN_OR_RETURN(total, count_below(inv, lambda_max));
  }
  TS_ASSIGN_OR_RETURN(Eigenbasis b, band_solve(op, lambda_max, total, total, o, limits));
  to_vertex_order(b, op, L, M);
  b.complete_below = lambda_max;
  b.stats.factorizations += 1;
  b.stats.seconds = seconds_since(t0);
  return b;
}

Result<Eigenbasis> laplace_eigenpairs(const SparseMatrix& L, const SparseMatrix& M, const EigenOptions& o, const Limits& limits) {
  TS_RETURN_IF_ERROR(check_operators(L, M));
  const Eigen::Index n = L.rows();
  if (o.k < 1 || o.k >= n) {
    return Status(ErrorCode::kInvalidArgument, "k = " + std::to_string(o.k) + " must be in [1, n) with n = " + std::to_string(n));
  }
  TS_RETURN_IF_ERROR(check_limit("requested eigenpairs", static_cast<std::uint64_t>(o.k), limits.max_eigenpairs));
  const auto t0 = std::chrono::steady_clock::now();
  const double area = area_of(M);
  TS_ASSIGN_OR_RETURN(const OrderedOperators op, order_operators(L, M, o.threads));
  double lambda_max = 0;
  std::int64_t count = 0;
  int factorizations = 0;
  std::int64_t solves = 0;
  if (o.k <= o.single_shift_up_to || o.k + 16 >= n) {
    const double sigma = std::isnan(o.sigma) ? -0.1 * 4.0 * std::numbers::pi / area : o.sigma;
    WindowWorkspace ws(op);
    TS_ASSIGN_OR_RETURN(const WindowPairs pairs, solve_window(ws, sigma, o.k, o));
    Eigenbasis b;
    b.values = pairs.values;
    b.vectors.resize(n, o.k);
    std::vector<Eigen::Index> all(static_cast<std::size_t>(o.k));
    std::iota(all.begin(), all.end(), Eigen::Index{0});
    form_vectors<double>(pairs, ws, all, b.vectors);
    b.stats.windows = 1;
    b.stats.computed = o.k;
    b.stats.factorizations = 1;
    b.stats.solves = pairs.solves;
    ws.basis = Eigen::MatrixXd();  // the inertia counts below reuse the factor's storage only
    // Lanczos can miss copies of a multiple eigenvalue: the inertia count just below the
    // largest eigenvalue found must equal the number found below it (copies of the largest
    // itself may go beyond k), else band mode, which checks itself, takes over.
    const double top = b.values.maxCoeff();
    const double below_top = top - 1e-9 * std::abs(top) - 1e-12 / area;
    TS_ASSIGN_OR_RETURN(const std::int64_t below, count_below(ws.op, below_top));
    b.stats.factorizations += 1;
    if (below == (b.values.array() < below_top).count()) {
      to_vertex_order(b, op, L, M);
      if (o.float_vectors) {
        b.vectors_f32 = b.vectors.cast<float>();
        b.vectors = Eigen::MatrixXd();
      }
      b.complete_below = below_top;
      b.stats.seconds = seconds_since(t0);
      return b;
    }
    lambda_max = top * (1 + 1e-9);
    TS_ASSIGN_OR_RETURN(count, count_below(ws.op, lambda_max));
    factorizations = b.stats.factorizations + 1;
    solves = b.stats.solves;
  } else {
    // Band mode: λ_max from Weyl's law, raised until the inertia count reaches k.
    lambda_max = 1.08 * 4.0 * std::numbers::pi * o.k / area;
    ShiftInvertOp inv(op);
    for (int attempt = 0; attempt < 20; ++attempt) {
      TS_ASSIGN_OR_RETURN(count, count_below(inv, lambda_max));
      ++factorizations;
      if (count >= o.k) break;
      lambda_max *= std::max(1.05, 1.03 * static_cast<double>(o.k) / std::max<std::int64_t>(count, 1));
    }
    // Every pair below λ_max is computed and k are kept, so a bracket well past the k-th
    // eigenvalue (Weyl's law is a few percent off on real meshes: the bumpy 100k sphere counted
    // 223 for k = 200, and each surplus pair costs ~0.5 % of the windows' work) is pulled in by
    // the secant rule on the counts, from N(0) = 0 (L is positive semi-definite). The spectrum
    // is a staircase of near-multiple clusters, so a guess may land in a gap below the k-th;
    // two guesses per round (k + slack and k + 4·slack or less), counted on two workers, so
    // that one round usually suffices (~0.15 s at 100k).
    const std::int64_t slack = std::max<std::int64_t>(2, o.k / 64);
    ShiftInvertOp other(op);
    double lo = 0, lo_count = 0;
    for (int round = 0; round < 2 && count > o.k + 2 * slack; ++round) {
      const auto secant = [&](std::int64_t target) {
        return lo + (lambda_max - lo) * (static_cast<double>(target) - lo_count) / (static_cast<double>(count) - lo_count);
      };
      const double guess[2] = {secant(o.k + slack), secant(std::min(o.k + 4 * slack, (o.k + count) / 2))};
      std::int64_t found[2] = {0, 0};
      ShiftInvertOp* const ops[2] = {&inv, &other};
      TS_RETURN_IF_ERROR(parallel_for(2, o.threads, [&](std::size_t i) -> Status {
        TS_ASSIGN_OR_RETURN(found[i], count_below(*ops[i], guess[i]));
        return Status();
      }));
      factorizations += 2;
      for (int i = 1; i >= 0; --i) {  // the higher guess first, so the lower one can still win
        if (found[i] >= o.k && guess[i] < lambda_max) {
          lambda_max = guess[i];
          count = found[i];
        } else if (found[i] < o.k && guess[i] > lo) {
          lo = guess[i];
          lo_count = static_cast<double>(found[i]);
        }
      }
    }
  }
  if (count < o.k) return Status(ErrorCode::kNotConverged, "could not bracket the k-th eigenvalue by inertia counts");
  TS_ASSIGN_OR_RETURN(Eigenbasis b, band_solve(op, lambda_max, count, o.k, o, limits));
  if (b.values.size() < o.k) return Status(ErrorCode::kNotConverged, "band mode returned fewer than k eigenpairs");
  to_vertex_order(b, op, L, M);
  b.complete_below = b.values(o.k - 1);
  b.stats.factorizations += factorizations;
  b.stats.solves += solves;
  b.stats.seconds = seconds_since(t0);
  return b;
}

Result<Eigenbasis> mesh_eigenbasis(const Mesh& mesh, const EigenOptions& options, MassKind mass) {
  TS_ASSIGN_OR_RETURN(CotanLaplacian L, cotan_laplacian(mesh));
  TS_ASSIGN_OR_RETURN(SparseMatrix M, mass_matrix(mesh, mass));
  return laplace_eigenpairs(L.L, M, options);
}

namespace {
constexpr char kBasisMagic[4] = {'T', 'S', 'E', 'B'};
void put64(std::vector<std::uint8_t>& out, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
std::uint64_t get64(const std::uint8_t* p) {
  std::uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v |= static_cast<std::uint64_t>(p[i]) << (8 * i);
  return v;
}
}  // namespace

std::vector<std::uint8_t> serialize(const Eigenbasis& basis) {
  std::vector<std::uint8_t> out(kBasisMagic, kBasisMagic + 4);
  put64(out, Eigenbasis::kVersion);
  put64(out, static_cast<std::uint64_t>(basis.vertices()));
  put64(out, static_cast<std::uint64_t>(basis.values.size()));
  put64(out, static_cast<std::uint64_t>(basis.zero_modes));
  put64(out, std::bit_cast<std::uint64_t>(basis.complete_below));
  for (Eigen::Index i = 0; i < basis.values.size(); ++i) put64(out, std::bit_cast<std::uint64_t>(basis.values(i)));
  with_vectors(basis, [&](const auto& V) {
    for (Eigen::Index c = 0; c < basis.values.size(); ++c) {
      for (Eigen::Index r = 0; r < V.rows(); ++r) put64(out, std::bit_cast<std::uint64_t>(static_cast<double>(V(r, c))));
    }
  });
  const std::uint32_t crc = crc32c(out);
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<std::uint8_t>(crc >> (8 * i)));
  return out;
}

Result<Eigenbasis> deserialize_eigenbasis(std::span<const std::uint8_t> bytes, const Limits& limits) {
  if (bytes.size() < 48) return Status(ErrorCode::kParseError, "eigenbasis: truncated header");
  if (std::memcmp(bytes.data(), kBasisMagic, 4) != 0) return Status(ErrorCode::kParseError, "eigenbasis: bad magic");
  const std::uint64_t version = get64(bytes.data() + 4), n = get64(bytes.data() + 12), k = get64(bytes.data() + 20),
                      zeros = get64(bytes.data() + 28);
  if (version != Eigenbasis::kVersion) return Status(ErrorCode::kUnsupported, "eigenbasis: version " + std::to_string(version));
  TS_RETURN_IF_ERROR(check_limit("eigenbasis vertex count", n, limits.max_vertices));
  TS_RETURN_IF_ERROR(check_limit("eigenbasis eigenpair count", k, limits.max_eigenpairs));
  const std::uint64_t expected = 44 + 8 * (k + n * k) + 4;
  if (bytes.size() != expected || zeros > k) {
    return Status(ErrorCode::kParseError, "eigenbasis: " + std::to_string(bytes.size()) + " bytes, expected " + std::to_string(expected));
  }
  std::uint32_t crc = 0;
  for (int i = 0; i < 4; ++i) crc |= static_cast<std::uint32_t>(bytes[expected - 4 + i]) << (8 * i);
  if (crc32c(bytes.first(expected - 4)) != crc) return Status(ErrorCode::kCorrupted, "eigenbasis: checksum mismatch");
  Eigenbasis b;
  b.zero_modes = static_cast<int>(zeros);
  b.complete_below = std::bit_cast<double>(get64(bytes.data() + 36));
  b.values.resize(static_cast<Eigen::Index>(k));
  b.vectors.resize(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(k));
  const std::uint8_t* p = bytes.data() + 44;
  for (Eigen::Index i = 0; i < b.values.size(); ++i, p += 8) b.values(i) = std::bit_cast<double>(get64(p));
  for (Eigen::Index c = 0; c < b.vectors.cols(); ++c) {
    for (Eigen::Index r = 0; r < b.vectors.rows(); ++r, p += 8) b.vectors(r, c) = std::bit_cast<double>(get64(p));
  }
  if (!b.values.allFinite() || !b.vectors.allFinite()) return Status(ErrorCode::kCorrupted, "eigenbasis: non-finite values");
  return b;
}

}  // namespace turnstyle
