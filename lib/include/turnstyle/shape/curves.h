// Polyline curves in R^d and the time-warping distances between them (thesis §2.3, §7.4.1):
// classic DTW, translation-invariant DTW (TIW), and continuous translation-invariant DTW
// (CTIW, after Efrat, Fan & Venkatasubramanian, "Curve matching, time warping, and light
// fields", J. Math. Imaging Vis. 2007).
#pragma once

#include <cstddef>
#include <functional>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "turnstyle/base/status.h"

namespace turnstyle {

/// #points by d, one point per row, in order.
using Curve = Eigen::MatrixXd;

/// Sum of segment lengths.
double curve_length(const Curve& curve);

/// `count` points evenly spaced by arc length, first and last kept (count ≥ 2).
Curve resample_by_arc_length(const Curve& curve, int count);

/// A distance and the warping path that realizes it: pairs (s, t) of curve parameters, where
/// parameter s ∈ [0, n−1] is the point s of A (fractional = between points), from (0, 0) to
/// (n−1, m−1), non-decreasing in both.
struct Warping {
  double distance = 0.0;
  std::vector<std::pair<double, double>> path;
};

/// Classic DTW: min over monotone, continuous vertex correspondences of Σ ‖a_i − b_j‖.
Result<Warping> dtw_distance(const Curve& a, const Curve& b);

/// Translation-invariant DTW: min over the same correspondences of
/// Σ_k ‖v_k − v_{k−1}‖ with v = a_i − b_j (the length of the correspondence path in
/// V(A, B) = A ⊕ −B, visiting vertices only). d(A, A + c) = 0.
Result<Warping> tiw_distance(const Curve& a, const Curve& b);

struct CtiwOptions {
  /// Evenly spaced Steiner points inside every cell edge of the parameter grid. Besides these,
  /// each edge carries the point where the other curve's vertex projects onto it, so that
  /// two samplings of one geometric curve are at distance ~0 whatever the resolution.
  int resolution = 2;
  bool with_path = true;
};

/// Continuous TIW: the length of the shortest monotone path from v(0,0) to v(n−1,m−1) on the
/// piecewise-affine surface V(A, B) = {a(s) − b(t)}, a(s), b(t) the polylines linearly
/// parametrized by point index. Each grid cell of V is a flat parallelogram, so the path is
/// straight inside a cell; it crosses cell edges at the Steiner points (dynamic programming
/// over cells in monotone order), then every crossing slides continuously along its edge to
/// the optimum of the route found. Converges from above as the resolution grows.
Result<Warping> ctiw_distance(const Curve& a, const Curve& b, const CtiwOptions& options = {});

/// Symmetric matrix of `distance(curves[i], curves[j])`, pairs computed on `threads` threads
/// (0 = hardware concurrency). The first failing pair's error is returned.
Result<Eigen::MatrixXd> distance_matrix(const std::vector<Curve>& curves,
                                        const std::function<Result<double>(const Curve&, const Curve&)>& distance,
                                        unsigned threads = 0);

}  // namespace turnstyle
