// Fill-reducing elimination orders for the sparse LDLᵀ factorizations of the spectral core
// (L − σM in shift-invert Lanczos and in inertia counts), computed once per operator and
// shared by every shift, since L − σM has the same pattern for every σ.
#pragma once

#include <span>
#include <vector>

#include "turnstyle/base/status.h"
#include "turnstyle/spectral/laplacian.h"

namespace turnstyle {

/// A fill-reducing order of the symmetric sparsity pattern of A by nested dissection
/// (George 1973): a part is split by a breadth-first level set of a pseudo-peripheral vertex
/// (thinned to the vertices that touch the far side), the separator is eliminated after both
/// halves, disconnected parts are ordered one by one, and parts of at most `leaf_size`
/// vertices are ordered by approximate minimum degree. Returns new_of_old: vertex i is
/// eliminated at position new_of_old[i] (a permutation of 0 … n−1). The pattern is taken as
/// that of A + Aᵀ. Error: A not square.
Result<std::vector<int>> nested_dissection_order(const SparseMatrix& A, int leaf_size = 128);

/// Approximate minimum degree (Amestoy, Davis and Duff; Eigen's AMDOrdering), as new_of_old.
Result<std::vector<int>> minimum_degree_order(const SparseMatrix& A);

/// The order with the smaller Cholesky factor of the two above, the way CHOLMOD chooses
/// between METIS and AMD: minimum degree wins on small meshes (below ~15k vertices on a
/// sphere), nested dissection on large ones (13 % less fill at 100k). The two are computed
/// on up to `threads` threads (0: hardware concurrency).
Result<std::vector<int>> fill_reducing_order(const SparseMatrix& A, unsigned threads = 0);

/// P A Pᵀ for the permutation new_of_old: entry (i, j) of A lands at
/// (new_of_old[i], new_of_old[j]). Both triangles are kept. Errors: A not square, or
/// new_of_old not a permutation of 0 … n−1.
Result<SparseMatrix> permute_symmetric(const SparseMatrix& A, std::span<const int> new_of_old);

/// Nonzeros of the Cholesky factor of A in its given order, diagonal included (row counts
/// from the elimination tree), the measure an ordering minimizes. A symmetric with both
/// triangles stored (the upper one is read). Error: A not square.
Result<long long> cholesky_factor_nonzeros(const SparseMatrix& A);

}  // namespace turnstyle
