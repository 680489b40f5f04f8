#include "turnstyle/base/parallel.h"
#include "turnstyle/shape/curves.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace turnstyle {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

Status check_pair(const Curve& a, const Curve& b) {
  if (a.rows() < 2 || b.rows() < 2) return Status(ErrorCode::kInvalidArgument, "curves need at least two points");
  if (a.cols() != b.cols() || a.cols() < 1) {
    return Status(ErrorCode::kInvalidArgument, "curves must have the same dimension (" + std::to_string(a.cols()) +
                                                   " vs " + std::to_string(b.cols()) + ")");
  }
  if (!a.allFinite() || !b.allFinite()) return Status(ErrorCode::kInvalidArgument, "curve has non-finite points");
  return Status();
}

/// Shared DP skeleton of DTW and TIW over vertex pairs; step(i', j', i, j) is the cost of
/// moving from correspondence (i', j') to (i, j), start(0, 0) the cost of the first.
template <class Step>
Warping vertex_warping(Eigen::Index n, Eigen::Index m, double start, const Step& step) {
  Eigen::MatrixXd D = Eigen::MatrixXd::Constant(n, m, kInf);
  Eigen::Matrix<std::int8_t, Eigen::Dynamic, Eigen::Dynamic> from(n, m);
  D(0, 0) = start;
  from(0, 0) = -1;
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < m; ++j) {
      if (i == 0 && j == 0) continue;
      double best = kInf;
      std::int8_t arg = -1;
      if (i > 0 && j > 0 && D(i - 1, j - 1) + step(i - 1, j - 1, i, j) < best) best = D(i - 1, j - 1) + step(i - 1, j - 1, i, j), arg = 0;
      if (i > 0 && D(i - 1, j) + step(i - 1, j, i, j) < best) best = D(i - 1, j) + step(i - 1, j, i, j), arg = 1;
      if (j > 0 && D(i, j - 1) + step(i, j - 1, i, j) < best) best = D(i, j - 1) + step(i, j - 1, i, j), arg = 2;
      D(i, j) = best;
      from(i, j) = arg;
    }
  }
  Warping w;
  w.distance = D(n - 1, m - 1);
  Eigen::Index i = n - 1, j = m - 1;
  while (true) {
    w.path.emplace_back(static_cast<double>(i), static_cast<double>(j));
    const auto f = from(i, j);
    if (f < 0) break;
    if (f == 0 || f == 1) --i;
    if (f == 0 || f == 2) --j;
  }
  std::reverse(w.path.begin(), w.path.end());
  return w;
}

}  // namespace

double curve_length(const Curve& curve) {
  double len = 0.0;
  for (Eigen::Index i = 1; i < curve.rows(); ++i) len += (curve.row(i) - curve.row(i - 1)).norm();
  return len;
}

Curve resample_by_arc_length(const Curve& curve, int count) {
  if (curve.rows() < 2 || count < 2) return curve;
  std::vector<double> s(static_cast<std::size_t>(curve.rows()), 0.0);
  for (Eigen::Index i = 1; i < curve.rows(); ++i) s[i] = s[i - 1] + (curve.row(i) - curve.row(i - 1)).norm();
  Curve out(count, curve.cols());
  Eigen::Index seg = 0;
  for (int k = 0; k < count; ++k) {
    const double target = s.back() * k / (count - 1);
    while (seg + 2 < curve.rows() && s[seg + 1] < target) ++seg;
    const double len = s[seg + 1] - s[seg];
    const double u = len > 0 ? std::clamp((target - s[seg]) / len, 0.0, 1.0) : 0.0;
    out.row(k) = (1 - u) * curve.row(seg) + u * curve.row(seg + 1);
  }
  out.row(0) = curve.row(0);
  out.row(count - 1) = curve.row(curve.rows() - 1);
  return out;
}

Result<Warping> dtw_distance(const Curve& a, const Curve& b) {
  TS_RETURN_IF_ERROR(check_pair(a, b));
  return vertex_warping(a.rows(), b.rows(), (a.row(0) - b.row(0)).norm(),
                        [&](Eigen::Index, Eigen::Index, Eigen::Index i, Eigen::Index j) { return (a.row(i) - b.row(j)).norm(); });
}

Result<Warping> tiw_distance(const Curve& a, const Curve& b) {
  TS_RETURN_IF_ERROR(check_pair(a, b));
  return vertex_warping(a.rows(), b.rows(), 0.0, [&](Eigen::Index pi, Eigen::Index pj, Eigen::Index i, Eigen::Index j) {
    return ((a.row(i) - a.row(pi)) - (b.row(j) - b.row(pj))).norm();
  });
}

namespace {

/// Steiner points of one cell edge: local parameters u ∈ [0, 1] (both ends included), their
/// path values and predecessors (global sample ids, −1 for the start). A view into the
/// grid's flat arrays.
struct EdgeSamples {
  int& count;
  double* u;
  double* value;
  std::int64_t* pred;
};

/// q(x) = a x² + 2 b x + c, the squared length of a segment whose end moves with x.
struct SquaredLength {
  double a, b, c;
};

/// argmin over [lo, hi] of √q0(x) + √q1(x), a convex function (each root is the norm of an
/// affine function of x): Newton's method on the derivative from `start`, kept inside the bracket
/// of the derivative's sign change and bisecting when a step leaves it.
double minimize_root_sum(const SquaredLength& q0, const SquaredLength& q1, double lo, double hi, double start) {
  // First and second derivative of the sum at x. A root at its zero (a kink, where the segment
  // has no length) contributes nothing: its one-sided slopes bracket zero.
  auto slope = [&](double x, double& d1, double& d2) {
    d1 = d2 = 0.0;
    for (const SquaredLength* q : {&q0, &q1}) {
      const double v = (q->a * x + 2 * q->b) * x + q->c;
      if (!(v > 1e-300)) continue;
      const double r = std::sqrt(v);
      d1 += (q->a * x + q->b) / r;
      d2 += std::max(0.0, q->a * q->c - q->b * q->b) / (v * r);
    }
  };
  double d1 = 0, d2 = 0;
  slope(lo, d1, d2);
  if (d1 >= 0) return lo;
  slope(hi, d1, d2);
  if (d1 <= 0) return hi;
  double x = (start > lo && start < hi) ? start : 0.5 * (lo + hi);
  for (int it = 0; it < 100 && hi - lo > 1e-13; ++it) {
    slope(x, d1, d2);
    if (d1 == 0) break;
    (d1 < 0 ? lo : hi) = x;
    double next = d2 > 0 ? x - d1 / d2 : lo - 1.0;
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    const double step = std::abs(next - x);
    x = next;
    if (step <= 1e-13) break;
  }
  return x;
}

class CtiwGrid {
 public:
  CtiwGrid(const Curve& a, const Curve& b, int resolution)
      : a_(a), b_(b), n_(a.rows() - 1), m_(b.rows() - 1), k_(resolution), slots_(resolution + 3) {
    const std::size_t edges = static_cast<std::size_t>((n_ + 1) * m_ + n_ * (m_ + 1));
    counts_.resize(edges);
    u_.resize(edges * slots_);
    value_.resize(edges * slots_);
    pred_.resize(edges * slots_);
    for (Eigen::Index i = 0; i <= n_; ++i) {
      for (Eigen::Index j = 0; j < m_; ++j) {
        // s = i fixed (point a_i); t runs along segment j of B.
        init_edge(V(i, j), projection(a_, i, b_, j));
      }
    }
    for (Eigen::Index i = 0; i < n_; ++i) {
      for (Eigen::Index j = 0; j <= m_; ++j) init_edge(H(i, j), projection(b_, j, a_, i));
    }
  }

  Warping solve(bool with_path) {
    // Boundary edges: along s = 0 or t = 0 the only way is along the edge itself.
    double acc = 0.0;
    for (Eigen::Index j = 0; j < m_; ++j) {
      EdgeSamples e = V(0, j);
      const double len = (b_.row(j + 1) - b_.row(j)).norm();
      for (int k = 0; k < e.count; ++k) {
        e.value[k] = acc + len * e.u[k];
        e.pred[k] = (j == 0 && k == 0) ? -1 : (k == 0 ? vid(0, j - 1, V(0, j - 1).count - 1) : vid(0, j, 0));
      }
      acc += len;
    }
    acc = 0.0;
    for (Eigen::Index i = 0; i < n_; ++i) {
      EdgeSamples e = H(i, 0);
      const double len = (a_.row(i + 1) - a_.row(i)).norm();
      for (int k = 0; k < e.count; ++k) {
        e.value[k] = acc + len * e.u[k];
        e.pred[k] = (i == 0 && k == 0) ? -1 : (k == 0 ? hid(i - 1, 0, H(i - 1, 0).count - 1) : hid(i, 0, 0));
      }
      acc += len;
    }
    for (Eigen::Index j = 0; j < m_; ++j) {
      for (Eigen::Index i = 0; i < n_; ++i) cell(i, j);
    }
    Warping w;
    const EdgeSamples right = V(n_, m_ - 1);
    const EdgeSamples top = H(n_ - 1, m_);
    const bool use_right = right.value[right.count - 1] <= top.value[top.count - 1];
    std::int64_t id = use_right ? vid(n_, m_ - 1, right.count - 1) : hid(n_ - 1, m_, top.count - 1);
    while (id >= 0) {
      w.path.push_back(position(id));
      id = pred_of(id);
    }
    if (w.path.back() != std::pair<double, double>{0.0, 0.0}) w.path.emplace_back(0.0, 0.0);
    std::reverse(w.path.begin(), w.path.end());
    w.path.erase(std::unique(w.path.begin(), w.path.end()), w.path.end());
    w.distance = refine(w.path);
    if (!with_path) w.path.clear();
    return w;
  }

 private:
  /// Cost of the straight move from p to q inside cell (i, j): |A_i Δs − B_j Δt|.
  double segment(Eigen::Index i, Eigen::Index j, const std::pair<double, double>& p, const std::pair<double, double>& q) const {
    const double ds = q.first - p.first, dt = q.second - p.second;
    double sum = 0.0;
    for (Eigen::Index k = 0; k < a_.cols(); ++k) {
      const double x = (a_(i + 1, k) - a_(i, k)) * ds - (b_(j + 1, k) - b_(j, k)) * dt;
      sum += x * x;
    }
    return std::sqrt(sum);
  }

  std::pair<Eigen::Index, Eigen::Index> cell_of(const std::pair<double, double>& p, const std::pair<double, double>& q) const {
    const double ms = 0.5 * (p.first + q.first), mt = 0.5 * (p.second + q.second);
    return {std::clamp<Eigen::Index>(static_cast<Eigen::Index>(std::floor(ms)), 0, n_ - 1),
            std::clamp<Eigen::Index>(static_cast<Eigen::Index>(std::floor(mt)), 0, m_ - 1)};
  }

  /// |w + y g|² as the quadratic of y it is, for the move (Δs, Δt) = (ds + y es, dt + y et)
  /// inside `cell` (w = A ds − B dt, g = A es − B et, A and B the cell's segments).
  SquaredLength squared_length(std::pair<Eigen::Index, Eigen::Index> cell, double ds, double es, double dt, double et) const {
    SquaredLength q{0, 0, 0};
    for (Eigen::Index k = 0; k < a_.cols(); ++k) {
      const double A = a_(cell.first + 1, k) - a_(cell.first, k), B = b_(cell.second + 1, k) - b_(cell.second, k);
      const double w = A * ds - B * dt, g = A * es - B * et;
      q.a += g * g;
      q.b += w * g;
      q.c += w * w;
    }
    return q;
  }

  /// Continuous refinement of the DP path: every crossing of a cell edge slides along its
  /// edge to the minimum of its two (convex) segment costs, the route and monotonicity kept
  /// (sweeps of exact one-crossing minimizations, minimize_root_sum). Removes most of the
  /// Steiner discretization error; returns the path length.
  double refine(std::vector<std::pair<double, double>>& path) const {
    auto length = [&] {
      double total = 0.0;
      for (std::size_t k = 1; k < path.size(); ++k) {
        const auto [ci, cj] = cell_of(path[k - 1], path[k]);
        total += segment(ci, cj, path[k - 1], path[k]);
      }
      return total;
    };
    // Which edge each crossing slides on, fixed by the route: a crossing that reaches an end
    // of its edge stays free to leave it. Corners stay where they are.
    struct Slide {
      bool free = false, on_s = false;
      double base = 0.0;
    };
    std::vector<Slide> slides(path.size());
    for (std::size_t k = 1; k + 1 < path.size(); ++k) {
      const auto& p = path[k];
      const bool on_s = p.first == std::floor(p.first), on_t = p.second == std::floor(p.second);
      if (on_s != on_t) slides[k] = {true, on_s, std::floor(on_s ? p.second : p.first)};
    }
    double before = length();
    for (int sweep = 0; sweep < 30; ++sweep) {
      for (std::size_t k = 1; k + 1 < path.size(); ++k) {
        if (!slides[k].free) continue;
        auto& p = path[k];
        const bool on_s = slides[k].on_s;
        const double base = slides[k].base;
        const auto c0 = cell_of(path[k - 1], p), c1 = cell_of(p, path[k + 1]);
        double& x = on_s ? p.second : p.first;
        double lo = std::max(base, on_s ? path[k - 1].second : path[k - 1].first);
        double hi = std::min(base + 1.0, on_s ? path[k + 1].second : path[k + 1].first);
        if (!(hi > lo)) continue;
        auto f = [&](double v) {
          const double keep = x;
          x = v;
          const double c = segment(c0.first, c0.second, path[k - 1], p) + segment(c1.first, c1.second, p, path[k + 1]);
          x = keep;
          return c;
        };
        // The two segments' squared lengths as quadratics of the move y = x' − x (p moving by y
        // along its edge lengthens the step in by y and shortens the step out by y).
        const auto& prev = path[k - 1];
        const auto& next = path[k + 1];
        const double es = on_s ? 0.0 : 1.0, et = on_s ? 1.0 : 0.0;
        const SquaredLength in = squared_length(c0, p.first - prev.first, es, p.second - prev.second, et);
        const SquaredLength out = squared_length(c1, next.first - p.first, -es, next.second - p.second, -et);
        // Clamped: x + (lo − x) may round past lo, and the path must stay monotone.
        const double best = std::clamp(x + minimize_root_sum(in, out, lo - x, hi - x, 0.0), lo, hi);
        if (f(best) < f(x)) x = best;
      }
      const double after = length();
      if (before - after <= 1e-13 * (1.0 + after)) {
        before = after;
        break;
      }
      before = after;
    }
    return before;
  }

  /// Parameter of the projection of point p of curve P onto segment q of curve Q.
  static double projection(const Curve& P, Eigen::Index p, const Curve& Q, Eigen::Index q) {
    double num = 0.0, den = 0.0;
    for (Eigen::Index k = 0; k < P.cols(); ++k) {
      const double d = Q(q + 1, k) - Q(q, k);
      num += (P(p, k) - Q(q, k)) * d;
      den += d * d;
    }
    return den > 0 ? num / den : 0.0;
  }

  /// The samples of one edge in increasing u: its ends, the k_ evenly spaced Steiner points
  /// and the projected point when it is inside.
  void init_edge(EdgeSamples e, double projected) {
    const bool inside = projected > 1e-12 && projected < 1 - 1e-12;
    e.count = 0;
    e.u[e.count++] = 0.0;
    for (int k = 1; k <= k_; ++k) {
      const double u = static_cast<double>(k) / (k_ + 1);
      if (inside && projected < u && e.u[e.count - 1] <= projected) e.u[e.count++] = projected;
      e.u[e.count++] = u;
    }
    if (inside && projected >= e.u[e.count - 1]) e.u[e.count++] = projected;
    e.u[e.count++] = 1.0;
    for (int k = 0; k < e.count; ++k) {
      e.value[k] = kInf;
      e.pred[k] = -1;
    }
  }

  // Edge numbering: vertical edges (s = i, t ∈ [j, j+1]) first, then horizontal ones.
  std::int64_t vedge(Eigen::Index i, Eigen::Index j) const { return i * m_ + j; }
  std::int64_t hedge(Eigen::Index i, Eigen::Index j) const { return (n_ + 1) * m_ + i * (m_ + 1) + j; }
  EdgeSamples edge(std::int64_t e) {
    const std::size_t o = static_cast<std::size_t>(e) * slots_;
    return {counts_[static_cast<std::size_t>(e)], &u_[o], &value_[o], &pred_[o]};
  }
  EdgeSamples V(Eigen::Index i, Eigen::Index j) { return edge(vedge(i, j)); }
  EdgeSamples H(Eigen::Index i, Eigen::Index j) { return edge(hedge(i, j)); }
  std::int64_t vid(Eigen::Index i, Eigen::Index j, int k) const { return vedge(i, j) * slots_ + k; }
  std::int64_t hid(Eigen::Index i, Eigen::Index j, int k) const { return hedge(i, j) * slots_ + k; }
  std::pair<double, double> position(std::int64_t id) const {
    const std::int64_t e = id / slots_;
    const double u = u_[static_cast<std::size_t>(id)];
    if (e < (n_ + 1) * m_) return {static_cast<double>(e / m_), static_cast<double>(e % m_) + u};
    const std::int64_t h = e - (n_ + 1) * m_;
    return {static_cast<double>(h / (m_ + 1)) + u, static_cast<double>(h % (m_ + 1))};
  }
  std::int64_t pred_of(std::int64_t id) const { return pred_[static_cast<std::size_t>(id)]; }

  /// Makes two samples that are one point (a corner shared by two edges) agree on the best
  /// value and its predecessor.
  static void join(EdgeSamples x, int kx, EdgeSamples y, int ky) {
    if (x.value[kx] < y.value[ky]) {
      y.value[ky] = x.value[kx];
      y.pred[ky] = x.pred[kx];
    } else if (y.value[ky] < x.value[kx]) {
      x.value[kx] = y.value[ky];
      x.pred[kx] = y.pred[ky];
    }
  }

  void cell(Eigen::Index i, Eigen::Index j) {
    EdgeSamples left = V(i, j);
    EdgeSamples bottom = H(i, j);
    EdgeSamples right = V(i + 1, j);
    EdgeSamples top = H(i, j + 1);
    // The bottom-left corner is one point on two entry edges.
    join(left, 0, bottom, 0);
    // The metric of this flat cell: |A Δs − B Δt|² = Δs² AA − 2 Δs Δt AB + Δt² BB.
    double AA = 0, AB = 0, BB = 0;
    for (Eigen::Index k = 0; k < a_.cols(); ++k) {
      const double A = a_(i + 1, k) - a_(i, k), B = b_(j + 1, k) - b_(j, k);
      AA += A * A;
      AB += A * B;
      BB += B * B;
    }
    auto cost = [&](double ds, double dt) { return std::sqrt(std::max(0.0, ds * ds * AA - 2 * ds * dt * AB + dt * dt * BB)); };
    // |A Δs − B Δt| ≥ | |A| Δs − |B| Δt |: an entry that cannot beat the best so far even at
    // this bound is passed over without its square root.
    const double lenA = std::sqrt(AA), lenB = std::sqrt(BB);
    auto bound = [&](double ds, double dt) { return std::abs(lenA * ds - lenB * dt); };
    // Entries (left: s = 0, t = u; bottom: s = u, t = 0 in cell-local coordinates), in
    // increasing u: the first one past the exit ends the monotone moves.
    auto relax = [&](EdgeSamples out, int k, double xs, double xt) {
      double best = out.value[k];
      std::int64_t arg = out.pred[k];
      for (int e = 0; e < left.count && left.u[e] <= xt; ++e) {
        const double dt = xt - left.u[e];
        if (left.value[e] + bound(xs, dt) >= best) continue;
        const double v = left.value[e] + cost(xs, dt);
        if (v < best) best = v, arg = vid(i, j, e);
      }
      for (int e = 0; e < bottom.count && bottom.u[e] <= xs; ++e) {
        const double ds = xs - bottom.u[e];
        if (bottom.value[e] + bound(ds, xt) >= best) continue;
        const double v = bottom.value[e] + cost(ds, xt);
        if (v < best) best = v, arg = hid(i, j, e);
      }
      out.value[k] = best;
      out.pred[k] = arg;
    };
    for (int k = 0; k < right.count; ++k) relax(right, k, 1.0, right.u[k]);
    for (int k = 0; k < top.count; ++k) relax(top, k, top.u[k], 1.0);
    // Shared corners of the exit edges with each other and with the next cells' edges.
    join(right, right.count - 1, top, top.count - 1);
    if (j + 1 < m_) join(top, 0, V(i, j + 1), 0);
    if (i + 1 < n_) join(right, 0, H(i + 1, j), 0);
  }

  const Curve& a_;
  const Curve& b_;
  Eigen::Index n_, m_;
  int k_;
  std::int64_t slots_;
  // Reused across calls on the same thread (a distance matrix runs thousands of pairs);
  // every slot used is written by init_edge before it is read.
  static thread_local std::vector<int> counts_;
  static thread_local std::vector<double> u_, value_;
  static thread_local std::vector<std::int64_t> pred_;
};

thread_local std::vector<int> CtiwGrid::counts_;
thread_local std::vector<double> CtiwGrid::u_;
thread_local std::vector<double> CtiwGrid::value_;
thread_local std::vector<std::int64_t> CtiwGrid::pred_;

}  // namespace

Result<Warping> ctiw_distance(const Curve& a, const Curve& b, const CtiwOptions& options) {
  TS_RETURN_IF_ERROR(check_pair(a, b));
  constexpr int kMaxResolution = 64;
  if (options.resolution < 0 || options.resolution > kMaxResolution) {
    return Status(ErrorCode::kInvalidArgument, "CTIW resolution must be 0…" + std::to_string(kMaxResolution));
  }
  try {
    CtiwGrid grid(a, b, options.resolution);
    return grid.solve(options.with_path);
  } catch (const std::bad_alloc&) {
    return Status(ErrorCode::kLimitExceeded, "CTIW: out of memory for a " + std::to_string(a.rows()) + " × " +
                                                 std::to_string(b.rows()) + " grid");
  }
}

Result<Eigen::MatrixXd> distance_matrix(const std::vector<Curve>& curves,
                                        const std::function<Result<double>(const Curve&, const Curve&)>& distance,
                                        unsigned threads) {
  const std::size_t n = curves.size();
  Eigen::MatrixXd D = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) pairs.emplace_back(i, j);
  }
  TS_RETURN_IF_ERROR(parallel_for(pairs.size(), threads, [&](std::size_t p) -> Status {
    const auto [i, j] = pairs[p];
    TS_ASSIGN_OR_RETURN(double d, distance(curves[i], curves[j]));
    D(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = D(static_cast<Eigen::Index>(j), static_cast<Eigen::Index>(i)) = d;
    return Status();
  }));
  return D;
}

}  // namespace turnstyle
