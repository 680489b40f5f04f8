#include <doctest/doctest.h>

#include <cmath>

#include "turnstyle/base/random.h"
#include "turnstyle/shape/curves.h"

using namespace turnstyle;

namespace {

Curve make(std::initializer_list<std::initializer_list<double>> rows) {
  Curve c(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(rows.begin()->size()));
  Eigen::Index i = 0;
  for (const auto& r : rows) {
    Eigen::Index j = 0;
    for (double x : r) c(i, j++) = x;
    ++i;
  }
  return c;
}

/// A wavy 2-D profile, densely sampled.
Curve wavy(int n, double phase = 0.0) {
  Curve c(n, 2);
  for (int i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / (n - 1);
    c(i, 0) = 0.3 + 0.2 * std::sin(6 * t + phase) + 0.1 * t;
    c(i, 1) = t;
  }
  return c;
}

/// The same polyline, sampled differently: every vertex kept and 0–3 extra points inserted at
/// random positions in every segment.
Curve resample_unevenly(const Curve& c, std::uint64_t seed) {
  Rng rng(seed);
  std::vector<Eigen::RowVectorXd> pts;
  for (Eigen::Index i = 0; i + 1 < c.rows(); ++i) {
    pts.push_back(c.row(i));
    std::vector<double> u;
    for (std::uint64_t k = rng.below(4); k > 0; --k) u.push_back(rng.uniform(0.05, 0.95));
    std::sort(u.begin(), u.end());
    for (double x : u) pts.push_back((1 - x) * c.row(i) + x * c.row(i + 1));
  }
  pts.push_back(c.row(c.rows() - 1));
  Curve out(static_cast<Eigen::Index>(pts.size()), c.cols());
  for (std::size_t i = 0; i < pts.size(); ++i) out.row(static_cast<Eigen::Index>(i)) = pts[i];
  return out;
}

void check_path(const Warping& w, double n, double m) {
  REQUIRE(w.path.size() >= 2);
  CHECK(w.path.front() == std::pair<double, double>{0.0, 0.0});
  CHECK(w.path.back() == std::pair<double, double>{n, m});
  for (std::size_t k = 1; k < w.path.size(); ++k) {
    // Monotone, and each step stays within one grid cell (continuous).
    REQUIRE(w.path[k].first >= w.path[k - 1].first);
    REQUIRE(w.path[k].second >= w.path[k - 1].second);
    REQUIRE(w.path[k].first - w.path[k - 1].first <= 1.0 + 1e-12);
    REQUIRE(w.path[k].second - w.path[k - 1].second <= 1.0 + 1e-12);
  }
}

}  // namespace

TEST_CASE("DTW and TIW on tiny hand-computed cases") {
  // A and B parallel unit segments one apart: DTW matches 0↔0 and 1↔1, each costing 1.
  const Curve a = make({{0, 0}, {1, 0}}), b = make({{0, 1}, {1, 1}});
  CHECK(dtw_distance(a, b)->distance == doctest::Approx(2.0));
  CHECK(tiw_distance(a, b)->distance == doctest::Approx(0.0));
  // 1-D: A = 0, 1, 2 and B = 0, 2. DTW best: (0,0) (1,0 or 1,1) (2,1) = 0 + 1 + 0 = 1.
  const Curve a1 = make({{0}, {1}, {2}}), b1 = make({{0}, {2}});
  CHECK(dtw_distance(a1, b1)->distance == doctest::Approx(1.0));
  // TIW: steps (0,0)→(1,0): |a1 − a0| = 1; (1,0)→(2,1): |(2−1) − (2−0)| = 1 → 2; or
  // (0,0)→(1,1): |1 − 2| = 1, then (2,1): |2 − 1| = 1 → 2. Best is 2.
  CHECK(tiw_distance(a1, b1)->distance == doctest::Approx(2.0));
  // A step pattern: A = (0,0),(1,0),(1,1) and B = (0,0),(1,1): TIW 0→diag cost |(1,0)−(1,1)| = 1,
  // then (2,1): |(0,1) − 0| = 1 → 2; or (1,0) then (2,1): 1 + |(0,1) − (1,1)| = 2; DTW 0 + 1 + 0 = 1.
  const Curve a2 = make({{0, 0}, {1, 0}, {1, 1}}), b2 = make({{0, 0}, {1, 1}});
  CHECK(dtw_distance(a2, b2)->distance == doctest::Approx(1.0));
  CHECK(tiw_distance(a2, b2)->distance == doctest::Approx(2.0));
  check_path(*dtw_distance(a2, b2), 2, 1);
}

TEST_CASE("CTIW is translation invariant and symmetric") {
  const Curve a = wavy(60), b = wavy(45, 0.7);
  Curve shifted = a;
  shifted.col(0).array() += 0.37;
  shifted.col(1).array() -= 1.5;
  auto self = ctiw_distance(a, shifted);
  REQUIRE(self.ok());
  CHECK(self->distance < 1e-9);
  check_path(*self, 59, 59);
  const double ab = ctiw_distance(a, b)->distance, ba = ctiw_distance(b, a)->distance;
  CHECK(ab > 0.05);
  CHECK(ab == doctest::Approx(ba).epsilon(1e-9));
  check_path(*ctiw_distance(a, b), 59, 44);
  // Translating one curve changes DTW but not TIW or CTIW.
  Curve bs = b;
  bs.col(0).array() += 0.5;
  CHECK(dtw_distance(a, bs)->distance > dtw_distance(a, b)->distance + 1.0);
  CHECK(tiw_distance(a, bs)->distance == doctest::Approx(tiw_distance(a, b)->distance));
  CHECK(ctiw_distance(a, bs)->distance == doctest::Approx(ab).epsilon(1e-9));
}

TEST_CASE("CTIW does not depend on how a curve is sampled, unlike discrete DTW and TIW") {
  const Curve base = wavy(120);
  const Curve a = resample_unevenly(base, 1), b = resample_unevenly(base, 2);
  REQUIRE(a.rows() != b.rows());
  const double length = curve_length(base);
  const double ctiw = ctiw_distance(a, b)->distance;
  CHECK(ctiw < 1e-3 * length);
  CHECK(tiw_distance(a, b)->distance > 10 * 1e-3 * length);
  CHECK(dtw_distance(a, b)->distance > 0.05 * length);
  double previous = INFINITY;
  for (int resolution : {0, 1, 3, 7, 15}) {  // nested Steiner sets
    CtiwOptions o;
    o.resolution = resolution;
    const double d = ctiw_distance(a, b, o)->distance;
    CHECK(d <= previous + 1e-9 * length);
    CHECK(d < 1e-3 * length);
    previous = d;
  }
  // Two samplings of one smooth curve differ only by chords: CTIW shrinks with density
  // while discrete TIW does not.
  const Curve smooth = wavy(8000);
  double last_ctiw = INFINITY;
  for (int n : {64, 128, 256}) {
    const Curve x = resample_by_arc_length(smooth, n), y = resample_by_arc_length(smooth, n + n / 5);
    const double c = ctiw_distance(x, y)->distance;
    CHECK(c < last_ctiw);
    CHECK(c < 0.1 * tiw_distance(x, y)->distance);
    last_ctiw = c;
  }
}

TEST_CASE("CTIW converges as the internal resolution grows") {
  const Curve a = wavy(40), b = wavy(33, 1.1);
  std::vector<double> d;
  for (int resolution : {1, 3, 7, 15, 31}) {
    CtiwOptions o;
    o.resolution = resolution;
    o.with_path = false;
    d.push_back(ctiw_distance(a, b, o)->distance);
  }
  for (std::size_t k = 1; k < d.size(); ++k) CHECK(d[k] <= d[k - 1] + 1e-12);
  // Successive refinements change less and less.
  CHECK(std::abs(d[4] - d[3]) <= 0.1 * std::abs(d[1] - d[0]));
  CHECK(std::abs(d[4] - d[3]) < 0.005 * d[4]);
  // Lower bound: the straight line from v00 to vnm.
  const double chord = ((a.row(a.rows() - 1) - b.row(b.rows() - 1)) - (a.row(0) - b.row(0))).norm();
  CHECK(d.back() >= chord - 1e-12);
}

TEST_CASE("curve helpers and bad input") {
  const Curve c = make({{0, 0}, {3, 0}, {3, 4}});
  CHECK(curve_length(c) == doctest::Approx(7.0));
  const Curve r = resample_by_arc_length(c, 8);
  CHECK(r.rows() == 8);
  CHECK((r.row(1) - r.row(0)).norm() == doctest::Approx(1.0));
  CHECK(r(7, 1) == 4.0);
  CHECK(dtw_distance(make({{0, 0}}), c).status().code() == ErrorCode::kInvalidArgument);
  CHECK(ctiw_distance(make({{0}, {1}}), c).status().code() == ErrorCode::kInvalidArgument);
  Curve bad = c;
  bad(1, 1) = NAN;
  CHECK_FALSE(tiw_distance(bad, c).ok());
  CtiwOptions o;
  o.resolution = 1000;
  CHECK(ctiw_distance(c, c, o).status().code() == ErrorCode::kInvalidArgument);
}

TEST_CASE("distance_matrix is symmetric with a zero diagonal, on any number of threads") {
  std::vector<Curve> curves;
  for (int i = 0; i < 7; ++i) curves.push_back(wavy(30 + i, 0.3 * i));
  auto f = [](const Curve& x, const Curve& y) -> Result<double> {
    TS_ASSIGN_OR_RETURN(auto w, ctiw_distance(x, y, {4, false}));
    return w.distance;
  };
  auto one = distance_matrix(curves, f, 1), two = distance_matrix(curves, f, 2);
  REQUIRE(one.ok());
  REQUIRE(two.ok());
  CHECK((*one - *two).cwiseAbs().maxCoeff() == 0.0);
  CHECK((*one - one->transpose()).cwiseAbs().maxCoeff() == 0.0);
  CHECK(one->diagonal().cwiseAbs().maxCoeff() == 0.0);
  CHECK((*one)(0, 6) > 0.0);
  curves.push_back(make({{0, 0}}));
  CHECK_FALSE(distance_matrix(curves, f, 2).ok());
}
