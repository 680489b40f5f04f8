#include <doctest/doctest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/SparseCholesky>
#include <cmath>
#include <numeric>

#include "turnstyle/base/random.h"
#include "turnstyle/spectral/ordering.h"
#include "turnstyle/spectral/sparse_ldlt.h"
#include "turnstyle/synth/synthetic.h"

using namespace turnstyle;

namespace {

/// L − σM of a mesh: symmetric, indefinite once σ passes the first eigenvalues.
SparseMatrix shifted_operator(const Mesh& mesh, double sigma) {
  SparseMatrix A = cotan_laplacian(mesh)->L - sigma * *mass_matrix(mesh);
  A.makeCompressed();
  return A;
}

SparseMatrix scrambled(const SparseMatrix& A, std::uint64_t seed) {
  std::vector<int> p(static_cast<std::size_t>(A.rows()));
  std::iota(p.begin(), p.end(), 0);
  Rng rng(seed);
  for (int i = static_cast<int>(p.size()) - 1; i > 0; --i) std::swap(p[static_cast<std::size_t>(i)], p[static_cast<std::size_t>(rng.below(static_cast<std::uint64_t>(i) + 1))]);
  auto r = permute_symmetric(A, p);
  REQUIRE(r.ok());
  return *r;
}

RowMajorMatrix random_block(Eigen::Index rows, Eigen::Index cols, std::uint64_t seed) {
  Rng rng(seed);
  RowMajorMatrix B(rows, cols);
  for (Eigen::Index i = 0; i < rows; ++i) {
    for (Eigen::Index j = 0; j < cols; ++j) B(i, j) = rng.uniform(-1.0, 1.0);
  }
  return B;
}

SupernodalLdlt factored(const SparseMatrix& A) {
  SupernodalLdlt f;
  REQUIRE(f.analyze(A).ok());
  const Status s = f.factorize(A);
  REQUIRE_MESSAGE(s.ok(), s.message());
  return f;
}

/// max over columns of ‖A x − b‖ / ‖b‖ after x = A⁻¹ b by the factorization.
double relative_residual(const SupernodalLdlt& f, const SparseMatrix& A, const RowMajorMatrix& B) {
  RowMajorMatrix X = B;
  REQUIRE(f.solve(X).ok());
  double worst = 0;
  for (Eigen::Index c = 0; c < B.cols(); ++c) {
    const Eigen::VectorXd x = X.col(c), b = B.col(c);
    worst = std::max(worst, (A * x - b).norm() / b.norm());
  }
  return worst;
}

}  // namespace

TEST_CASE("supernodal LDLᵀ solves an indefinite L − σM and counts its negative eigenvalues (Sylvester)") {
  const Mesh mesh = synth::icosphere(3);  // 642 vertices; eigenvalues near l(l+1)
  for (const double sigma : {-1.0, 8.0, 25.0}) {
    for (const bool scramble : {false, true}) {
      CAPTURE(sigma);
      CAPTURE(scramble);
      SparseMatrix A = shifted_operator(mesh, sigma);
      if (scramble) A = scrambled(A, 11);
      const SupernodalLdlt f = factored(A);
      for (const Eigen::Index width : {1, 2, 5}) CHECK(relative_residual(f, A, random_block(A.rows(), width, 3 + width)) < 1e-10);
      const Eigen::VectorXd eigenvalues = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(Eigen::MatrixXd(A)).eigenvalues();
      CHECK(f.negative_pivots() == (eigenvalues.array() < 0).count());
    }
  }
}

TEST_CASE("supernodal LDLᵀ stores the factor's nonzeros the elimination tree predicts, in fewer supernodes than columns") {
  const SparseMatrix A = shifted_operator(synth::bumpy_sphere(20000, 5), -1.0);
  for (const bool nested : {false, true}) {
    CAPTURE(nested);
    SparseMatrix B = A;
    if (nested) B = *permute_symmetric(A, *nested_dissection_order(A));
    const SupernodalLdlt f = factored(B);
    CHECK(f.factor_nonzeros() == *cholesky_factor_nonzeros(B));
    CHECK(f.stored_entries() >= f.factor_nonzeros());
    CHECK(f.stored_entries() < 2 * f.factor_nonzeros());  // amalgamation's explicit zeros stay bounded
    CHECK(f.supernodes() < B.rows() / 2);
    CHECK(relative_residual(f, B, random_block(B.rows(), 2, 9)) < 1e-10);
  }
}

TEST_CASE("supernodal LDLᵀ agrees with Eigen's simplicial LDLᵀ on a mesh operator") {
  const SparseMatrix A = shifted_operator(synth::bumpy_sphere(5000, 2), 40.0);
  Eigen::SimplicialLDLT<SparseMatrix> reference(A);
  REQUIRE(reference.info() == Eigen::Success);
  const SupernodalLdlt f = factored(A);
  const RowMajorMatrix B = random_block(A.rows(), 3, 4);
  RowMajorMatrix X = B;
  REQUIRE(f.solve(X).ok());
  for (Eigen::Index c = 0; c < B.cols(); ++c) {
    const Eigen::VectorXd expected = reference.solve(Eigen::VectorXd(B.col(c)));
    CHECK((Eigen::VectorXd(X.col(c)) - expected).norm() <= 1e-9 * expected.norm());
  }
  CHECK(f.negative_pivots() == (reference.vectorD().array() < 0).count());
}

TEST_CASE("supernodal LDLᵀ on patterns that are not meshes: diagonal, disconnected blocks, arrow, 1 × 1") {
  std::vector<Eigen::Triplet<double>> t;
  const int n = 300;
  Rng rng(7);
  for (int i = 0; i < n; ++i) t.emplace_back(i, i, 4.0 + rng.uniform(0.0, 1.0));
  SparseMatrix D(n, n);
  D.setFromTriplets(t.begin(), t.end());
  // Three disconnected random blocks and an arrow (one dense row and column).
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < 3; ++k) {
      const int j = (i / 100) * 100 + static_cast<int>(rng.below(100));
      if (j == i) continue;
      const double v = rng.uniform(-0.5, 0.5);
      t.emplace_back(i, j, v);
      t.emplace_back(j, i, v);
    }
  }
  SparseMatrix blocks(n, n);
  blocks.setFromTriplets(t.begin(), t.end());
  std::vector<Eigen::Triplet<double>> arrow;
  for (int i = 0; i < n; ++i) {
    arrow.emplace_back(i, i, i == 0 ? 1000.0 : 2.0);
    if (i > 0) {
      arrow.emplace_back(0, i, 1.0);
      arrow.emplace_back(i, 0, 1.0);
    }
  }
  SparseMatrix arrowhead(n, n);
  arrowhead.setFromTriplets(arrow.begin(), arrow.end());
  SparseMatrix one(1, 1);
  one.insert(0, 0) = -3.0;
  for (SparseMatrix* A : {&D, &blocks, &arrowhead, &one}) {
    A->makeCompressed();
    const SupernodalLdlt f = factored(*A);
    CHECK(relative_residual(f, *A, random_block(A->rows(), 2, 5)) < 1e-12);
    const Eigen::VectorXd eigenvalues = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(Eigen::MatrixXd(*A)).eigenvalues();
    CHECK(f.negative_pivots() == (eigenvalues.array() < 0).count());
  }
}

TEST_CASE("supernodal LDLᵀ refactors new values on the analyzed pattern") {
  const Mesh mesh = synth::icosphere(3);
  const SparseMatrix A = shifted_operator(mesh, -1.0), B = shifted_operator(mesh, 30.0);
  SupernodalLdlt f;
  REQUIRE(f.analyze(A).ok());
  REQUIRE(f.factorize(A).ok());
  const std::int64_t below_first = f.negative_pivots();
  REQUIRE(f.factorize(B).ok());
  CHECK(below_first == 0);
  CHECK(f.negative_pivots() > 0);
  CHECK(relative_residual(f, B, random_block(B.rows(), 2, 1)) < 1e-10);
  // The values alone (in B's storage order) give the same factorization, and a copy of the
  // analysis factors on its own while sharing the symbolic part.
  SupernodalLdlt copy = f;
  REQUIRE(copy.factorize(std::span<const double>(A.valuePtr(), static_cast<std::size_t>(A.nonZeros()))).ok());
  CHECK(copy.negative_pivots() == below_first);
  CHECK(f.negative_pivots() > 0);
  CHECK(relative_residual(copy, A, random_block(A.rows(), 1, 3)) < 1e-10);
  const std::vector<double> too_few(static_cast<std::size_t>(A.nonZeros()) - 1, 1.0);
  CHECK(copy.factorize(too_few).code() == ErrorCode::kInvalidArgument);
  CHECK(copy.negative_pivots() == -1);
}

TEST_CASE("supernodal LDLᵀ rejects bad input with an error") {
  SupernodalLdlt f;
  SparseMatrix rect(3, 4);
  rect.insert(0, 0) = 1.0;
  rect.makeCompressed();
  CHECK(f.analyze(rect).code() == ErrorCode::kInvalidArgument);
  const SparseMatrix A = shifted_operator(synth::icosphere(2), -1.0);
  CHECK(f.factorize(A).code() == ErrorCode::kInvalidArgument);  // not analyzed
  const std::vector<double> values(4, 1.0);
  CHECK(f.factorize(values).code() == ErrorCode::kInvalidArgument);  // not analyzed
  RowMajorMatrix X = random_block(A.rows(), 2, 2);
  CHECK(f.solve(X).code() == ErrorCode::kInvalidArgument);  // not factored
  REQUIRE(f.analyze(A).ok());
  CHECK(f.negative_pivots() == -1);
  const SparseMatrix other = shifted_operator(synth::icosphere(1), -1.0);
  CHECK(f.factorize(other).code() == ErrorCode::kInvalidArgument);  // another pattern
  SparseMatrix with_nan = A;
  with_nan.coeffRef(0, 0) = std::nan("");
  CHECK(f.factorize(with_nan).code() == ErrorCode::kNumericalFailure);
  CHECK(f.solve(X).code() == ErrorCode::kInvalidArgument);  // the failed factorization left nothing to solve with
  REQUIRE(f.factorize(A).ok());
  RowMajorMatrix short_rhs = random_block(A.rows() - 1, 2, 2);
  CHECK(f.solve(short_rhs).code() == ErrorCode::kInvalidArgument);
  // [[0, 1], [1, 0]] is nonsingular but has no LDLᵀ without pivoting.
  SparseMatrix swap(2, 2);
  swap.insert(0, 0) = 0.0;
  swap.insert(1, 0) = 1.0;
  swap.insert(0, 1) = 1.0;
  swap.insert(1, 1) = 0.0;
  swap.makeCompressed();
  SupernodalLdlt g;
  REQUIRE(g.analyze(swap).ok());
  CHECK(g.factorize(swap).code() == ErrorCode::kNumericalFailure);
  SparseMatrix loose(2, 2);
  loose.insert(0, 0) = 1.0;
  CHECK(g.analyze(loose).code() == ErrorCode::kInvalidArgument);  // uncompressed storage
}
