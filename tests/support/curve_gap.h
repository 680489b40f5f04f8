// Distances between 2-D polylines for the outline tests: what a test compares two outline
// curves (radius, height) with when it asks for their shapes, not their sampling, to agree.
#pragma once
#include <algorithm>
#include <cmath>

#include "turnstyle/shape/curves.h"

namespace turnstyle::test {

/// Distance from point q to the polyline c.
inline double to_polyline(const Eigen::RowVector2d& q, const Curve& c) {
  double best = INFINITY;
  for (Eigen::Index i = 0; i + 1 < c.rows(); ++i) {
    const Eigen::RowVector2d a = c.row(i), d = c.row(i + 1) - c.row(i);
    const double t = d.squaredNorm() > 0 ? std::clamp((q - a).dot(d) / d.squaredNorm(), 0.0, 1.0) : 0.0;
    best = std::min(best, (q - (a + t * d)).norm());
  }
  return best;
}

/// The Hausdorff distance of the two polylines' vertices to each other's polyline.
inline double hausdorff(const Curve& a, const Curve& b) {
  double h = 0;
  for (Eigen::Index i = 0; i < a.rows(); ++i) h = std::max(h, to_polyline(a.row(i), b));
  for (Eigen::Index i = 0; i < b.rows(); ++i) h = std::max(h, to_polyline(b.row(i), a));
  return h;
}

}  // namespace turnstyle::test
