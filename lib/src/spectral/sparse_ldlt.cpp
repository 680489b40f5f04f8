#include "turnstyle/spectral/sparse_ldlt.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <new>
#include <string>

namespace turnstyle {
namespace {

using ColumnBlock = Eigen::Map<Eigen::MatrixXd>;

/// Columns per block in the dense partial factorization: the panel's own updates are
/// matrix–vector products, the trailing ones a matrix product per block.
constexpr int kPanel = 32;

/// The lower triangle of A by rows (strictly lower entries, column indices ascending): what
/// the elimination tree and the column counts read, row by row.
struct LowerRows {
  std::vector<int> start, column;
};

LowerRows lower_rows(const SparseMatrix& A) {
  const int n = static_cast<int>(A.cols());
  LowerRows r;
  r.start.assign(static_cast<std::size_t>(n) + 1, 0);
  for (int j = 0; j < n; ++j) {
    for (SparseMatrix::InnerIterator it(A, j); it; ++it) {
      if (it.row() > j) ++r.start[static_cast<std::size_t>(it.row()) + 1];
    }
  }
  for (int i = 0; i < n; ++i) r.start[static_cast<std::size_t>(i) + 1] += r.start[static_cast<std::size_t>(i)];
  r.column.resize(static_cast<std::size_t>(r.start.back()));
  std::vector<int> fill(r.start.begin(), r.start.end() - 1);
  for (int j = 0; j < n; ++j) {  // columns in ascending order, so each row's list is sorted
    for (SparseMatrix::InnerIterator it(A, j); it; ++it) {
      if (it.row() > j) r.column[static_cast<std::size_t>(fill[static_cast<std::size_t>(it.row())]++)] = j;
    }
  }
  return r;
}

/// Elimination tree (Liu 1986, with path compression): parent[j] is the first row below j
/// in column j of L, −1 for a root.
std::vector<int> elimination_tree(const LowerRows& lower, int n) {
  std::vector<int> parent(static_cast<std::size_t>(n), -1), ancestor(static_cast<std::size_t>(n), -1);
  for (int i = 0; i < n; ++i) {
    for (int p = lower.start[static_cast<std::size_t>(i)]; p < lower.start[static_cast<std::size_t>(i) + 1]; ++p) {
      for (int r = lower.column[static_cast<std::size_t>(p)]; r != -1 && r != i;) {
        const int next = ancestor[static_cast<std::size_t>(r)];
        ancestor[static_cast<std::size_t>(r)] = i;
        if (next == -1) parent[static_cast<std::size_t>(r)] = i;
        r = next;
      }
    }
  }
  return parent;
}

/// A depth-first postorder of the forest `parent` (children in ascending order), as
/// old_of_post.
std::vector<int> postorder(const std::vector<int>& parent) {
  const int n = static_cast<int>(parent.size());
  std::vector<int> head(static_cast<std::size_t>(n), -1), next(static_cast<std::size_t>(n), -1);
  for (int j = n - 1; j >= 0; --j) {  // prepend in descending order: lists come out ascending
    const int p = parent[static_cast<std::size_t>(j)];
    if (p >= 0) {
      next[static_cast<std::size_t>(j)] = head[static_cast<std::size_t>(p)];
      head[static_cast<std::size_t>(p)] = j;
    }
  }
  std::vector<int> order, stack;
  order.reserve(static_cast<std::size_t>(n));
  for (int root = 0; root < n; ++root) {
    if (parent[static_cast<std::size_t>(root)] != -1) continue;
    stack.push_back(root);
    while (!stack.empty()) {
      const int j = stack.back();
      const int child = head[static_cast<std::size_t>(j)];
      if (child == -1) {
        order.push_back(j);
        stack.pop_back();
      } else {
        head[static_cast<std::size_t>(j)] = next[static_cast<std::size_t>(child)];  // consume the child
        stack.push_back(child);
      }
    }
  }
  return order;
}

/// Whether amalgamating a child supernode into its parent is worth its explicit zeros: 10 %
/// zeros up to 16 columns, 2 % up to 48, 1 % beyond — tighter than CHOLMOD's default (which
/// allows 80 % up to 16 columns), because here the solves, which stream every stored entry,
/// cost more than the factorization (100k vertices: 5.8M stored for 5.0M nonzeros, solves
/// 16 % faster than with CHOLMOD's rule, factorization 8 % slower).
bool worth_merging(std::int64_t columns, std::int64_t stored, std::int64_t nonzeros) {
  const double zeros = static_cast<double>(stored - nonzeros) / static_cast<double>(stored);
  return (columns <= 16 && zeros < 0.1) || (columns <= 48 && zeros < 0.02) || zeros < 0.01;
}

std::int64_t trapezoid(std::int64_t columns, std::int64_t height) { return columns * height - columns * (columns - 1) / 2; }

/// The elimination tree in postorder: each postordered column's parent (−1: a root) and
/// number of children.
struct PostTree {
  std::vector<int> parent, children;
};

PostTree postordered_tree(const std::vector<int>& parent_old, const std::vector<int>& post_of_old) {
  const std::size_t n = parent_old.size();
  PostTree t{std::vector<int>(n, -1), std::vector<int>(n, 0)};
  for (std::size_t j = 0; j < n; ++j) {
    const int p = parent_old[j];
    if (p >= 0) {
      t.parent[static_cast<std::size_t>(post_of_old[j])] = post_of_old[static_cast<std::size_t>(p)];
      ++t.children[static_cast<std::size_t>(post_of_old[static_cast<std::size_t>(p)])];
    }
  }
  return t;
}

/// Column counts of L (diagonal included) by row subtrees: row i of L holds the etree paths
/// from each k with A(i, k) ≠ 0 up to i (Liu 1986); each column is counted once per row it
/// reaches. Postordered columns.
std::vector<std::int64_t> column_counts(const LowerRows& lower, const std::vector<int>& old_of_post, const std::vector<int>& post_of_old,
                                        const std::vector<int>& parent) {
  const int n = static_cast<int>(parent.size());
  std::vector<std::int64_t> count(static_cast<std::size_t>(n), 0);
  std::vector<int> mark(static_cast<std::size_t>(n), -1);
  for (int i = 0; i < n; ++i) {
    const int old_i = old_of_post[static_cast<std::size_t>(i)];
    mark[static_cast<std::size_t>(i)] = i;
    ++count[static_cast<std::size_t>(i)];
    for (int p = lower.start[static_cast<std::size_t>(old_i)]; p < lower.start[static_cast<std::size_t>(old_i) + 1]; ++p) {
      for (int j = post_of_old[static_cast<std::size_t>(lower.column[static_cast<std::size_t>(p)])]; mark[static_cast<std::size_t>(j)] != i;
           j = parent[static_cast<std::size_t>(j)]) {
        mark[static_cast<std::size_t>(j)] = i;
        ++count[static_cast<std::size_t>(j)];
      }
    }
  }
  return count;
}

/// A supernode: columns [first, first + columns), `below` rows under its diagonal block, and
/// the nonzeros of L it holds (its explicit zeros excluded).
struct Node {
  int first, columns;
  std::int64_t below, nonzeros;
};

/// Fundamental supernodes (a column joins its only child's supernode when its structure is
/// the child's minus the child itself), amalgamated with the last child when worth_merging.
std::vector<Node> supernodes_of(const PostTree& tree, const std::vector<std::int64_t>& count) {
  const int n = static_cast<int>(count.size());
  const auto& parent = tree.parent;
  std::vector<Node> nodes;
  for (int j = 0; j < n;) {
    int last = j;
    while (last + 1 < n && parent[static_cast<std::size_t>(last)] == last + 1 && tree.children[static_cast<std::size_t>(last) + 1] == 1 &&
           count[static_cast<std::size_t>(last)] == count[static_cast<std::size_t>(last) + 1] + 1) {
      ++last;
    }
    Node node{j, last - j + 1, count[static_cast<std::size_t>(last)] - 1, 0};
    for (int c = j; c <= last; ++c) node.nonzeros += count[static_cast<std::size_t>(c)];
    while (!nodes.empty()) {
      const Node& child = nodes.back();
      const int child_parent = parent[static_cast<std::size_t>(child.first + child.columns - 1)];
      if (child_parent < node.first || child_parent >= node.first + node.columns) break;
      const std::int64_t columns = child.columns + node.columns;
      const std::int64_t nonzeros = child.nonzeros + node.nonzeros;
      if (!worth_merging(columns, trapezoid(columns, columns + node.below), nonzeros)) break;
      node = Node{child.first, static_cast<int>(columns), node.below, nonzeros};
      nodes.pop_back();
    }
    nodes.push_back(node);
    j = last + 1;
  }
  return nodes;
}

/// Each supernode's children as linked lists, in ascending order.
struct ChildLists {
  std::vector<int> head, next;
};

ChildLists child_lists(const std::vector<int>& parent) {
  const int count = static_cast<int>(parent.size());
  ChildLists l{std::vector<int>(parent.size(), -1), std::vector<int>(parent.size(), -1)};
  for (int s = count - 1; s >= 0; --s) {
    const int p = parent[static_cast<std::size_t>(s)];
    if (p >= 0) {
      l.next[static_cast<std::size_t>(s)] = l.head[static_cast<std::size_t>(p)];
      l.head[static_cast<std::size_t>(p)] = s;
    }
  }
  return l;
}

/// Row structures: a supernode's rows below it are those of its columns in A and those of its
/// children's structures, past its last column (children precede their parent). Fills `rows`
/// (sized by rows_start); false when a structure disagrees with the column counts.
bool fill_row_structures(const SparseMatrix& A, const std::vector<Node>& nodes, const std::vector<int>& first, const ChildLists& children,
                         const std::vector<int>& old_of_post, const std::vector<int>& post_of_old,
                         const std::vector<std::int64_t>& rows_start, std::vector<int>& rows_out) {
  std::vector<int> mark(post_of_old.size(), -1);
  std::vector<int> rows;
  for (int s = 0; s < static_cast<int>(nodes.size()); ++s) {
    const int begin = first[static_cast<std::size_t>(s)], end = first[static_cast<std::size_t>(s) + 1];
    rows.clear();
    auto add = [&](int row) {
      if (row >= end && mark[static_cast<std::size_t>(row)] != s) {
        mark[static_cast<std::size_t>(row)] = s;
        rows.push_back(row);
      }
    };
    for (int c = begin; c < end; ++c) {
      const int old_c = old_of_post[static_cast<std::size_t>(c)];
      for (SparseMatrix::InnerIterator it(A, old_c); it; ++it) {
        if (it.row() > old_c) add(post_of_old[static_cast<std::size_t>(it.row())]);
      }
    }
    for (int c = children.head[static_cast<std::size_t>(s)]; c != -1; c = children.next[static_cast<std::size_t>(c)]) {
      for (std::int64_t p = rows_start[static_cast<std::size_t>(c)]; p < rows_start[static_cast<std::size_t>(c) + 1]; ++p) {
        add(rows_out[static_cast<std::size_t>(p)]);
      }
    }
    if (static_cast<std::int64_t>(rows.size()) != nodes[static_cast<std::size_t>(s)].below) return false;
    std::sort(rows.begin(), rows.end());
    std::copy(rows.begin(), rows.end(), rows_out.begin() + rows_start[static_cast<std::size_t>(s)]);
  }
  return true;
}

}  // namespace

Status SupernodalLdlt::analyze(const SparseMatrix& A) {
  *this = SupernodalLdlt();
  if (A.rows() != A.cols()) return Status(ErrorCode::kInvalidArgument, "LDLᵀ: the matrix is not square");
  if (A.rows() >= INT_MAX / 2 || A.nonZeros() >= INT_MAX) return Status(ErrorCode::kLimitExceeded, "LDLᵀ: matrix too large for 32-bit indices");
  if (!A.isCompressed()) return Status(ErrorCode::kInvalidArgument, "LDLᵀ: the matrix must be in compressed storage");
  const int n = static_cast<int>(A.rows());
  Symbolic sym;
  try {
    const LowerRows lower = lower_rows(A);
    const std::vector<int> parent_old = elimination_tree(lower, n);
    sym.old_of_post = postorder(parent_old);
    sym.post_of_old.assign(static_cast<std::size_t>(n), 0);
    for (int k = 0; k < n; ++k) sym.post_of_old[static_cast<std::size_t>(sym.old_of_post[static_cast<std::size_t>(k)])] = k;
    const PostTree tree = postordered_tree(parent_old, sym.post_of_old);
    const std::vector<std::int64_t> count = column_counts(lower, sym.old_of_post, sym.post_of_old, tree.parent);
    for (int j = 0; j < n; ++j) sym.factor_nonzeros += count[static_cast<std::size_t>(j)];
    const std::vector<Node> nodes = supernodes_of(tree, count);
    const int supernodes = static_cast<int>(nodes.size());
    sym.first.resize(static_cast<std::size_t>(supernodes) + 1);
    std::vector<int> node_of_column(static_cast<std::size_t>(n));
    for (int s = 0; s < supernodes; ++s) {
      sym.first[static_cast<std::size_t>(s)] = nodes[static_cast<std::size_t>(s)].first;
      for (int c = 0; c < nodes[static_cast<std::size_t>(s)].columns; ++c) node_of_column[static_cast<std::size_t>(nodes[static_cast<std::size_t>(s)].first + c)] = s;
    }
    sym.first.back() = n;
    sym.parent.assign(static_cast<std::size_t>(supernodes), -1);
    for (int s = 0; s < supernodes; ++s) {
      const int p = tree.parent[static_cast<std::size_t>(sym.first[static_cast<std::size_t>(s) + 1] - 1)];
      if (p >= 0) sym.parent[static_cast<std::size_t>(s)] = node_of_column[static_cast<std::size_t>(p)];
    }
    sym.rows_start.assign(static_cast<std::size_t>(supernodes) + 1, 0);
    for (int s = 0; s < supernodes; ++s) sym.rows_start[static_cast<std::size_t>(s) + 1] = sym.rows_start[static_cast<std::size_t>(s)] + nodes[static_cast<std::size_t>(s)].below;
    sym.rows.resize(static_cast<std::size_t>(sym.rows_start.back()));
    const ChildLists children = child_lists(sym.parent);
    if (!fill_row_structures(A, nodes, sym.first, children, sym.old_of_post, sym.post_of_old, sym.rows_start, sym.rows)) {
      *this = SupernodalLdlt();
      return Status(ErrorCode::kInternal, "LDLᵀ analysis: a supernode's structure disagrees with its column counts");
    }
    // Storage: the blocks, and the multifrontal stack replayed once for its peak.
    sym.values_start.assign(static_cast<std::size_t>(supernodes) + 1, 0);
    std::int64_t stack = 0, stack_peak = 0, update_peak = 0, product_peak = 0;
    for (int s = 0; s < supernodes; ++s) {
      const std::int64_t columns = sym.first[static_cast<std::size_t>(s) + 1] - sym.first[static_cast<std::size_t>(s)];
      const std::int64_t below = nodes[static_cast<std::size_t>(s)].below;
      sym.values_start[static_cast<std::size_t>(s) + 1] = sym.values_start[static_cast<std::size_t>(s)] + columns * (columns + below);
      for (int c = children.head[static_cast<std::size_t>(s)]; c != -1; c = children.next[static_cast<std::size_t>(c)]) {
        const std::int64_t b = nodes[static_cast<std::size_t>(c)].below;
        stack -= b * b;
      }
      update_peak = std::max(update_peak, below * below);
      sym.max_below = std::max<Eigen::Index>(sym.max_below, below);
      product_peak = std::max(product_peak, below * columns);
      stack += below * below;
      stack_peak = std::max(stack_peak, stack);
    }
    sym.stack_size = stack_peak;
    sym.update_size = update_peak;
    sym.product_size = product_peak;
    sym.pattern_outer.assign(A.outerIndexPtr(), A.outerIndexPtr() + n + 1);
    sym.pattern_inner.assign(A.innerIndexPtr(), A.innerIndexPtr() + A.nonZeros());
  } catch (const std::bad_alloc&) {
    *this = SupernodalLdlt();
    return Status(ErrorCode::kLimitExceeded, "LDLᵀ analysis ran out of memory");
  }
  sym.n = n;
  sym_ = std::make_shared<const Symbolic>(std::move(sym));
  return Status();
}

SupernodalLdlt::Supernode SupernodalLdlt::supernode(int s) const {
  const auto i = static_cast<std::size_t>(s);
  return {sym_->first[i], sym_->first[i + 1] - sym_->first[i], sym_->rows_start[i + 1] - sym_->rows_start[i], sym_->rows.data() + sym_->rows_start[i]};
}

Status SupernodalLdlt::factorize(const SparseMatrix& A) {
  factored_ = false;
  if (!sym_) return Status(ErrorCode::kInvalidArgument, "LDLᵀ: factorize before analyze");
  if (A.rows() != sym_->n || A.cols() != sym_->n || !A.isCompressed() ||
      !std::equal(sym_->pattern_outer.begin(), sym_->pattern_outer.end(), A.outerIndexPtr()) ||
      !std::equal(sym_->pattern_inner.begin(), sym_->pattern_inner.end(), A.innerIndexPtr())) {
    return Status(ErrorCode::kInvalidArgument, "LDLᵀ: the matrix does not have the analyzed pattern");
  }
  return factorize(std::span<const double>(A.valuePtr(), static_cast<std::size_t>(A.nonZeros())));
}

Status SupernodalLdlt::factorize(std::span<const double> a_values) {
  factored_ = false;
  if (!sym_) return Status(ErrorCode::kInvalidArgument, "LDLᵀ: factorize before analyze");
  if (a_values.size() != sym_->pattern_inner.size()) {
    return Status(ErrorCode::kInvalidArgument, "LDLᵀ: " + std::to_string(a_values.size()) + " values for a pattern of " +
                                                   std::to_string(sym_->pattern_inner.size()));
  }
  try {  // the numeric storage, allocated by the first factorization (copies of an analysis share none)
    values_.assign(static_cast<std::size_t>(sym_->values_start.back()), 0.0);
    d_.resize(static_cast<std::size_t>(sym_->n));
    stack_.resize(static_cast<std::size_t>(sym_->stack_size));
    update_.resize(static_cast<std::size_t>(sym_->update_size));
    product_.resize(static_cast<std::size_t>(sym_->product_size));
    local_.resize(static_cast<std::size_t>(sym_->n));
  } catch (const std::bad_alloc&) {
    return Status(ErrorCode::kLimitExceeded, "LDLᵀ: out of memory for the factor");
  }
  const int supernodes = static_cast<int>(sym_->first.size()) - 1;
  std::int64_t top = 0;  // end of the stack of update matrices
  // Supernodes whose update matrices are on the stack, in push order.
  std::vector<int> pushed;
  for (int s = 0; s < supernodes; ++s) {
    const auto [first, columns, below, rows] = supernode(s);
    const Eigen::Index height = columns + below;
    ColumnBlock S(values_.data() + sym_->values_start[static_cast<std::size_t>(s)], height, columns);
    ColumnBlock U(update_.data(), below, below);
    for (int c = 0; c < columns; ++c) local_[static_cast<std::size_t>(first + c)] = c;
    for (std::int64_t i = 0; i < below; ++i) local_[static_cast<std::size_t>(rows[i])] = columns + static_cast<int>(i);
    // Assemble: A's lower entries of these columns, then the children's update matrices.
    for (int c = 0; c < columns; ++c) {
      const int old_c = sym_->old_of_post[static_cast<std::size_t>(first + c)];
      for (std::int64_t p = sym_->pattern_outer[static_cast<std::size_t>(old_c)]; p < sym_->pattern_outer[static_cast<std::size_t>(old_c) + 1]; ++p) {
        const int row = sym_->pattern_inner[static_cast<std::size_t>(p)];
        if (row >= old_c) S(local_[static_cast<std::size_t>(sym_->post_of_old[static_cast<std::size_t>(row)])], c) += a_values[static_cast<std::size_t>(p)];
      }
    }
    for (Eigen::Index c = 0; c < below; ++c) U.col(c).tail(below - c).setZero();
    while (!pushed.empty() && sym_->parent[static_cast<std::size_t>(pushed.back())] == s) {
      const int child = pushed.back();
      pushed.pop_back();
      const auto [child_first, child_columns, b, child_rows] = supernode(child);
      top -= b * b;
      const ColumnBlock Uc(stack_.data() + top, b, b);
      for (std::int64_t a = 0; a < b; ++a) {
        const int ta = local_[static_cast<std::size_t>(child_rows[a])];
        if (ta < columns) {
          for (std::int64_t r = a; r < b; ++r) S(local_[static_cast<std::size_t>(child_rows[r])], ta) += Uc(r, a);
        } else {
          for (std::int64_t r = a; r < b; ++r) U(local_[static_cast<std::size_t>(child_rows[r])] - columns, ta - columns) += Uc(r, a);
        }
      }
    }
    // Partial LDLᵀ of the front's first `columns` columns, by panels.
    double* d = d_.data() + first;
    for (int k0 = 0; k0 < columns; k0 += kPanel) {
      const int kb = std::min(kPanel, columns - k0);
      for (int j = k0; j < k0 + kb; ++j) {
        const Eigen::Index tail = height - j;
        if (j > k0) {
          Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kPanel, 1> w(j - k0);
          for (int t = k0; t < j; ++t) w(t - k0) = d[t] * S(j, t);
          S.col(j).segment(j, tail).noalias() -= S.block(j, k0, tail, j - k0) * w;
        }
        const double pivot = S(j, j);
        if (!(pivot != 0) || !std::isfinite(pivot)) {
          return Status(ErrorCode::kNumericalFailure, "LDLᵀ: zero or non-finite pivot at column " + std::to_string(first + j));
        }
        d[j] = pivot;
        S.col(j).segment(j + 1, tail - 1) /= pivot;
      }
      const int trailing = columns - k0 - kb;
      if (trailing == 0) continue;
      const Eigen::MatrixXd W = S.block(k0 + kb, k0, trailing, kb) * Eigen::Map<const Eigen::VectorXd>(d + k0, kb).asDiagonal();
      S.block(k0 + kb, k0 + kb, trailing, trailing).triangularView<Eigen::Lower>() -= S.block(k0 + kb, k0, trailing, kb) * W.transpose();
      if (below > 0) S.block(columns, k0 + kb, below, trailing).noalias() -= S.block(columns, k0, below, kb) * W.transpose();
    }
    if (below == 0) continue;
    // The Schur complement handed to the parent: U −= L₂₁ D L₂₁ᵀ.
    ColumnBlock W(product_.data(), below, columns);
    W = S.bottomRows(below) * Eigen::Map<const Eigen::VectorXd>(d, columns).asDiagonal();
    U.triangularView<Eigen::Lower>() -= S.bottomRows(below) * W.transpose();
    std::copy(update_.data(), update_.data() + below * below, stack_.data() + top);
    top += below * below;
    pushed.push_back(s);
  }
  factored_ = true;
  return Status();
}

template <int Width>
void SupernodalLdlt::solve_postordered(RowMajorMatrix& Y) const {
  const int width = Width > 0 ? Width : static_cast<int>(Y.cols());
  const int supernodes = static_cast<int>(sym_->first.size()) - 1;
  double* y = Y.data();
  // L y = x, supernode by supernode: the dense unit-triangular block, then the rows below
  // gathered into one block and subtracted once.
  for (int s = 0; s < supernodes; ++s) {
    const auto [first, columns, below, rows] = supernode(s);
    const double* block = values_.data() + sym_->values_start[static_cast<std::size_t>(s)];
    const std::int64_t height = columns + below;
    double* ys = y + static_cast<std::int64_t>(first) * width;
    for (int c = 0; c < columns; ++c) {
      const double* l = block + c * height;
      const double* yc = ys + c * width;
      for (int r = c + 1; r < columns; ++r) {
        for (int k = 0; k < width; ++k) ys[r * width + k] -= l[r] * yc[k];
      }
    }
    if (below == 0) continue;
    double* g = gather_.data();
    std::fill(g, g + below * width, 0.0);
    int c = 0;
    if constexpr (Width > 0) {  // four columns per pass over the gathered block
      for (; c + 4 <= columns; c += 4) {
        const double* l = block + c * height + columns;
        const double* yc = ys + c * Width;
        for (std::int64_t i = 0; i < below; ++i) {
          for (int k = 0; k < Width; ++k) {
            g[i * Width + k] += l[i] * yc[k] + l[i + height] * yc[Width + k] + l[i + 2 * height] * yc[2 * Width + k] +
                                l[i + 3 * height] * yc[3 * Width + k];
          }
        }
      }
    }
    for (; c < columns; ++c) {
      const double* l = block + c * height + columns;
      const double* yc = ys + c * width;
      for (std::int64_t i = 0; i < below; ++i) {
        for (int k = 0; k < width; ++k) g[i * width + k] += l[i] * yc[k];
      }
    }
    for (std::int64_t i = 0; i < below; ++i) {
      double* yr = y + static_cast<std::int64_t>(rows[i]) * width;
      for (int k = 0; k < width; ++k) yr[k] -= g[i * width + k];
    }
  }
  for (Eigen::Index j = 0; j < sym_->n; ++j) {
    const double inverse = 1.0 / d_[static_cast<std::size_t>(j)];
    for (int k = 0; k < width; ++k) y[j * width + k] *= inverse;
  }
  // Lᵀ x = y in reverse: the rows below gathered, then the transposed triangular block.
  for (int s = supernodes - 1; s >= 0; --s) {
    const auto [first, columns, below, rows] = supernode(s);
    const double* block = values_.data() + sym_->values_start[static_cast<std::size_t>(s)];
    const std::int64_t height = columns + below;
    double* ys = y + static_cast<std::int64_t>(first) * width;
    if (below > 0) {
      double* g = gather_.data();
      for (std::int64_t i = 0; i < below; ++i) {
        const double* yr = y + static_cast<std::int64_t>(rows[i]) * width;
        for (int k = 0; k < width; ++k) g[i * width + k] = yr[k];
      }
      int c = 0;
      if constexpr (Width > 0) {  // four columns per pass over the gathered block
        for (; c + 4 <= columns; c += 4) {
          const double* l = block + c * height + columns;
          double acc[4][Width] = {};
          for (std::int64_t i = 0; i < below; ++i) {
            for (int k = 0; k < Width; ++k) {
              const double gi = g[i * Width + k];
              acc[0][k] += l[i] * gi;
              acc[1][k] += l[i + height] * gi;
              acc[2][k] += l[i + 2 * height] * gi;
              acc[3][k] += l[i + 3 * height] * gi;
            }
          }
          for (int q = 0; q < 4; ++q) {
            for (int k = 0; k < Width; ++k) ys[(c + q) * Width + k] -= acc[q][k];
          }
        }
      }
      for (; c < columns; ++c) {
        const double* l = block + c * height + columns;
        for (int k = 0; k < width; ++k) {
          double sum = 0;
          for (std::int64_t i = 0; i < below; ++i) sum += l[i] * g[i * width + k];
          ys[c * width + k] -= sum;
        }
      }
    }
    for (int c = columns - 1; c >= 0; --c) {
      const double* l = block + c * height;
      double* yc = ys + c * width;
      for (int r = c + 1; r < columns; ++r) {
        for (int k = 0; k < width; ++k) yc[k] -= l[r] * ys[r * width + k];
      }
    }
  }
}

Status SupernodalLdlt::solve(Eigen::Ref<RowMajorMatrix> X) const {
  if (!factored_) return Status(ErrorCode::kInvalidArgument, "LDLᵀ: solve before a successful factorization");
  if (X.rows() != sym_->n) return Status(ErrorCode::kInvalidArgument, "LDLᵀ: right-hand side of the wrong size");
  const Eigen::Index width = X.cols();
  work_.resize(sym_->n, width);
  gather_.resize(std::max<Eigen::Index>(1, sym_->max_below), width);
  for (Eigen::Index i = 0; i < sym_->n; ++i) work_.row(sym_->post_of_old[static_cast<std::size_t>(i)]) = X.row(i);
  if (width == 1) solve_postordered<1>(work_);
  else if (width == 2) solve_postordered<2>(work_);
  else solve_postordered<0>(work_);
  for (Eigen::Index i = 0; i < sym_->n; ++i) X.row(i) = work_.row(sym_->post_of_old[static_cast<std::size_t>(i)]);
  return Status();
}

std::int64_t SupernodalLdlt::negative_pivots() const {
  if (!factored_) return -1;
  return std::count_if(d_.begin(), d_.end(), [](double v) { return v < 0; });
}

}  // namespace turnstyle
