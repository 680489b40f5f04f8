#include <doctest/doctest.h>

#include <Eigen/SparseCholesky>
#include <algorithm>
#include <numeric>

#include "turnstyle/base/random.h"
#include "turnstyle/spectral/ordering.h"
#include "turnstyle/synth/synthetic.h"

using namespace turnstyle;

namespace {

bool is_permutation_of_n(const std::vector<int>& p) {
  std::vector<int> sorted = p;
  std::sort(sorted.begin(), sorted.end());
  for (std::size_t i = 0; i < sorted.size(); ++i) {
    if (sorted[i] != static_cast<int>(i)) return false;
  }
  return true;
}

// The functions under test, for inputs that must succeed.
std::vector<int> nd_order(const SparseMatrix& A, int leaf = 128) {
  auto r = nested_dissection_order(A, leaf);
  REQUIRE(r.ok());
  return *r;
}
SparseMatrix permuted(const SparseMatrix& A, const std::vector<int>& p) {
  auto r = permute_symmetric(A, p);
  REQUIRE(r.ok());
  return *r;
}
long long fill(const SparseMatrix& A) {
  auto r = cholesky_factor_nonzeros(A);
  REQUIRE(r.ok());
  return *r;
}

/// L + M of a mesh: the pattern and a positive definite matrix to factor.
SparseMatrix operator_of(const Mesh& mesh) { return cotan_laplacian(mesh)->L + *mass_matrix(mesh); }

long long eigen_factor_nonzeros(const SparseMatrix& A) {  // Eigen's LDLᵀ in the given order, diagonal included
  Eigen::SimplicialLDLT<SparseMatrix, Eigen::Lower, Eigen::NaturalOrdering<int>> ldlt(A);
  REQUIRE(ldlt.info() == Eigen::Success);
  return ldlt.matrixL().nestedExpression().nonZeros() + A.rows();
}

long long amd_factor_nonzeros(const SparseMatrix& A) {
  Eigen::SimplicialLDLT<SparseMatrix, Eigen::Lower, Eigen::AMDOrdering<int>> ldlt(A);
  REQUIRE(ldlt.info() == Eigen::Success);
  return ldlt.matrixL().nestedExpression().nonZeros() + A.rows();
}

std::vector<int> random_permutation(int n, std::uint64_t seed) {
  std::vector<int> p(static_cast<std::size_t>(n));
  std::iota(p.begin(), p.end(), 0);
  Rng rng(seed);
  for (int i = n - 1; i > 0; --i) std::swap(p[static_cast<std::size_t>(i)], p[static_cast<std::size_t>(rng.below(static_cast<std::uint64_t>(i) + 1))]);
  return p;
}

}  // namespace

TEST_CASE("permute_symmetric moves entry (i, j) to (p[i], p[j]) and keeps the spectrum") {
  const SparseMatrix A = operator_of(synth::icosphere(2));
  const auto p = random_permutation(static_cast<int>(A.rows()), 3);
  const SparseMatrix B = permuted(A, p);
  REQUIRE(B.nonZeros() == A.nonZeros());
  for (int j = 0; j < A.outerSize(); ++j) {
    for (SparseMatrix::InnerIterator it(A, j); it; ++it) {
      CHECK(B.coeff(p[static_cast<std::size_t>(it.row())], p[static_cast<std::size_t>(j)]) == it.value());
    }
  }
  CHECK(Eigen::MatrixXd(B).trace() == doctest::Approx(Eigen::MatrixXd(A).trace()));
}

TEST_CASE("cholesky_factor_nonzeros counts what Eigen's factorization stores") {
  const SparseMatrix A = operator_of(synth::icosphere(3));
  CHECK(fill(A) == eigen_factor_nonzeros(A));
  const SparseMatrix B = permuted(A, random_permutation(static_cast<int>(A.rows()), 5));
  CHECK(fill(B) == eigen_factor_nonzeros(B));
}

TEST_CASE("nested dissection: a permutation whose fill beats a scrambled order, and AMD's on a large mesh") {
  for (std::int64_t vertices : {2000, 20000}) {
    CAPTURE(vertices);
    const SparseMatrix A = operator_of(synth::bumpy_sphere(vertices, 2));
    // Scramble first, so that neither order can profit from the generator's own numbering.
    const SparseMatrix S = permuted(A, random_permutation(static_cast<int>(A.rows()), 11));
    const auto order = nd_order(S);
    REQUIRE(order.size() == static_cast<std::size_t>(S.rows()));
    REQUIRE(is_permutation_of_n(order));
    const long long nd = fill(permuted(S, order));
    const long long scrambled = fill(S);
    const long long amd = amd_factor_nonzeros(S);
    MESSAGE("fill: nested dissection ", nd, ", AMD ", amd, ", scrambled ", scrambled);
    CHECK(nd * 8 < scrambled);
    CHECK(nd < amd * 12 / 10);
    if (vertices >= 20000) CHECK(nd < amd);
    // fill_reducing_order takes the better of the two.
    CHECK(fill(permuted(S, *fill_reducing_order(S))) == std::min(nd, amd));
    // … and the same order whether the two candidates run on one thread or two.
    CHECK(*fill_reducing_order(S, 1) == *fill_reducing_order(S, 2));
    CHECK(amd == fill(permuted(S, *minimum_degree_order(S))));
  }
}

TEST_CASE("nested dissection on disconnected, tiny and path-like patterns") {
  // Two spheres side by side: each component is ordered within its own block of positions.
  const Mesh first = synth::icosphere(3), other = synth::icosphere(2);
  const Mesh two = concatenate(first, synth::transform_mesh(other, {Eigen::Matrix3d::Identity(), {3, 0, 0}, 1.0}));
  const auto offset = static_cast<std::ptrdiff_t>(first.num_vertices());
  const SparseMatrix A = operator_of(two);
  const auto order = nd_order(A, 16);
  REQUIRE(is_permutation_of_n(order));
  const auto [lo, hi] = std::minmax_element(order.begin() + offset, order.end());
  CHECK(*hi - *lo + 1 == static_cast<int>(other.num_vertices()));  // contiguous: no fill across
  CHECK(fill(permuted(A, order)) < amd_factor_nonzeros(A) * 11 / 10);

  // Smaller than a leaf, a single vertex and a path (every separator one vertex).
  SparseMatrix tiny(3, 3);
  tiny.setIdentity();
  CHECK(is_permutation_of_n(nd_order(tiny)));
  SparseMatrix one(1, 1);
  one.insert(0, 0) = 1;
  CHECK(nd_order(one) == std::vector<int>{0});
  const int n = 1000;
  std::vector<Eigen::Triplet<double>> t;
  for (int i = 0; i < n; ++i) {
    t.emplace_back(i, i, 2.0);
    if (i + 1 < n) t.emplace_back(i, i + 1, -1.0), t.emplace_back(i + 1, i, -1.0);
  }
  SparseMatrix path(n, n);
  path.setFromTriplets(t.begin(), t.end());
  const auto po = nd_order(path, 8);
  REQUIRE(is_permutation_of_n(po));
  // Nested dissection of a path fills at most a few entries per separator level.
  CHECK(fill(permuted(path, po)) < 3 * n);
}

TEST_CASE("orderings: a non-square matrix, a short or repeated permutation are errors") {
  const SparseMatrix wide(3, 4);
  CHECK(nested_dissection_order(wide).status().code() == ErrorCode::kInvalidArgument);
  CHECK(minimum_degree_order(wide).status().code() == ErrorCode::kInvalidArgument);
  CHECK(fill_reducing_order(wide).status().code() == ErrorCode::kInvalidArgument);
  CHECK(cholesky_factor_nonzeros(wide).status().code() == ErrorCode::kInvalidArgument);
  CHECK(permute_symmetric(wide, std::vector<int>{0, 1, 2}).status().code() == ErrorCode::kInvalidArgument);
  SparseMatrix A(3, 3);
  A.setIdentity();
  CHECK(permute_symmetric(A, std::vector<int>{0, 1}).status().code() == ErrorCode::kInvalidArgument);
  CHECK(permute_symmetric(A, std::vector<int>{0, 1, 1}).status().code() == ErrorCode::kInvalidArgument);
  CHECK(permute_symmetric(A, std::vector<int>{0, 1, 3}).status().code() == ErrorCode::kInvalidArgument);
  CHECK(permute_symmetric(A, std::vector<int>{0, -1, 2}).status().code() == ErrorCode::kInvalidArgument);
  CHECK(permute_symmetric(A, std::vector<int>{2, 0, 1}).ok());
  // An empty operator is a valid (empty) order.
  CHECK(nested_dissection_order(SparseMatrix(0, 0))->empty());
}
