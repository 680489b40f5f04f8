// Supernodal sparse LDLᵀ of a symmetric matrix (the factorization behind every shift-invert
// solve and inertia count of the spectral core): A = P L D Lᵀ Pᵀ with L unit lower
// triangular, D diagonal, no pivoting, P the postorder of A's elimination tree (which keeps
// A's own fill-reducing order; see ordering.h for choosing that).
//
// Columns with the same structure below them are grouped into supernodes (Ashcraft and
// Grimes 1989; relaxed amalgamation after Duff and Reid's multifrontal method), each stored
// as one dense column-major block and factored by the multifrontal method (Liu 1992): a
// dense frontal matrix per supernode, its Schur complement handed up the elimination tree
// on a stack. Dense blocks turn the factorization into matrix products instead of the
// one-entry-at-a-time updates of a simplicial LDLᵀ, and a solve into streaming the blocks.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "turnstyle/base/status.h"
#include "turnstyle/spectral/laplacian.h"

namespace turnstyle {

/// Rows stored one after another: the layout of a block of right-hand sides, so that one
/// pass over the factor serves every column of the block.
using RowMajorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

class SupernodalLdlt {
 public:
  /// Symbolic analysis of A's pattern (A square, both triangles stored, symmetric pattern;
  /// the lower triangle is read): elimination tree, postorder, column counts, supernodes,
  /// their row structures and the sizes of the storage the first factorization allocates.
  /// An analyzed object may be copied (one per thread): the copies share the (immutable)
  /// symbolic part and factor independently.
  /// Errors: A not square or not compressed, an index count beyond 32-bit indices.
  Status analyze(const SparseMatrix& A);

  /// Numeric factorization of A, which must have the analyzed pattern (values may change,
  /// entries outside the pattern are an error). Errors: no analysis, a pattern mismatch, a
  /// zero or non-finite pivot (the factorization without pivoting does not exist).
  Status factorize(const SparseMatrix& A);

  /// The same for the matrix with the analyzed pattern and these values (in the order of
  /// its compressed storage), so that a caller changing only values keeps no matrix of its
  /// own. Errors: as above, and a value count other than the pattern's.
  Status factorize(std::span<const double> values);

  /// X ← A⁻¹ X for the factored A; X has n rows and any number of columns. Uses the
  /// object's own workspace: one solve at a time per object.
  /// Errors: no successful factorization, X of the wrong height.
  Status solve(Eigen::Ref<RowMajorMatrix> X) const;

  /// Negative entries of D: by Sylvester's law of inertia, the number of negative
  /// eigenvalues of A (−1 before a successful factorization).
  std::int64_t negative_pivots() const;

  /// Size of A (0 before analysis).
  Eigen::Index rows() const { return sym_ ? sym_->n : 0; }

  /// Entries stored for L, the dense supernodal blocks' explicit zeros included.
  std::int64_t stored_entries() const { return sym_ ? sym_->values_start.back() : 0; }

  /// Nonzeros of L (diagonal included) without amalgamation's explicit zeros.
  std::int64_t factor_nonzeros() const { return sym_ ? sym_->factor_nonzeros : 0; }

  /// Number of supernodes.
  Eigen::Index supernodes() const { return sym_ ? static_cast<Eigen::Index>(sym_->first.size()) - 1 : 0; }

 private:
  struct Supernode {
    int first, columns;   // columns [first, first + columns)
    std::int64_t below;   // rows below them
    const int* rows;      // … which are these
  };
  Supernode supernode(int s) const;
  template <int Width>
  void solve_postordered(RowMajorMatrix& Y) const;

  /// What analyze computes; never changed afterwards, so copies share it.
  struct Symbolic {
    Eigen::Index n = 0;
    std::int64_t factor_nonzeros = 0;
    Eigen::Index max_below = 0;
    std::vector<int> post_of_old, old_of_post;  // the elimination-tree postorder
    std::vector<int> first;                     // supernode s holds columns [first[s], first[s+1])
    std::vector<int> parent;                    // supernode parent (−1: a root)
    std::vector<std::int64_t> rows_start;       // below-rows of s: rows[rows_start[s] …]
    std::vector<int> rows;                      // (postordered, ascending, all past s's columns)
    std::vector<std::int64_t> values_start;     // block of s: (columns + below) × columns, column-major
    std::vector<std::int64_t> pattern_outer;    // A's pattern at analysis (factorize checks it
    std::vector<int> pattern_inner;             // and reads A's entries through it)
    // Sizes of the numeric phase's workspaces.
    std::int64_t stack_size = 0, update_size = 0, product_size = 0;
  };
  std::shared_ptr<const Symbolic> sym_;
  bool factored_ = false;
  std::vector<double> values_, d_;
  // Workspaces of the numeric phase (allocated by the first factorization) and of a solve.
  std::vector<int> local_;
  std::vector<double> stack_, update_, product_;
  mutable RowMajorMatrix work_, gather_;
};

}  // namespace turnstyle
