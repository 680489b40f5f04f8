// Style/function likelihoods, assignment, multi-step sorting, consistency and replacement
// (thesis chapter 7) on constructed dissimilarity matrices.
#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>
#include <vector>

#include <doctest/doctest.h>

#include "turnstyle/base/random.h"
#include "turnstyle/decide/style.h"

using namespace turnstyle;

namespace {

/// Shapes of a full styles × functions grid, shape index = style · functions + function.
std::vector<ShapeLabel> grid_labels(int styles, int functions) {
  std::vector<ShapeLabel> labels;
  for (int s = 0; s < styles; ++s) {
    for (int f = 0; f < functions; ++f) labels.push_back({s, f});
  }
  return labels;
}

Eigen::MatrixXd random_symmetric(int n, Rng& rng, double lo, double hi) {
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) m(i, j) = m(j, i) = rng.uniform(lo, hi);
  }
  return m;
}

/// A random metric with the diagonal property (Definition 7.1): d = a·ds + b·df + c·ds·df with
/// random positive per-pair style and function dissimilarities; style is the fainter signal.
Eigen::MatrixXd diagonal_property_metric(int styles, int functions, Rng& rng) {
  const Eigen::MatrixXd ds = random_symmetric(styles, rng, 0.1, 1.0), df = random_symmetric(functions, rng, 0.1, 1.0);
  const double a = rng.uniform(0.05, 0.5), b = rng.uniform(1.0, 3.0), c = rng.uniform(0.0, 0.5);
  const int n = styles * functions;
  Eigen::MatrixXd d(n, n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      const double s = ds(i / functions, j / functions), f = df(i % functions, j % functions);
      d(i, j) = a * s + b * f + c * s * f;
    }
  }
  return d;
}

/// The thesis's chess protocol: one training style and one training function, the rest unknown.
std::vector<ShapeLabel> one_style_one_function(const std::vector<ShapeLabel>& truth, int style, int function) {
  std::vector<ShapeLabel> known = truth;
  for (ShapeLabel& l : known) {
    if (l.style != style && l.function != function) l = {};
  }
  return known;
}

int mismatches(const std::vector<ShapeLabel>& a, const std::vector<ShapeLabel>& b) {
  int m = 0;
  for (std::size_t i = 0; i < a.size(); ++i) m += a[i] != b[i];
  return m;
}

int argmax(const Eigen::VectorXd& v) {
  Eigen::Index i = 0;
  v.maxCoeff(&i);
  return static_cast<int>(i);
}

double brute_force_assignment(const Eigen::MatrixXd& cost) {
  std::vector<int> cols(static_cast<std::size_t>(cost.cols()));
  std::iota(cols.begin(), cols.end(), 0);
  double best = std::numeric_limits<double>::infinity();
  do {
    double sum = 0;
    for (Eigen::Index r = 0; r < cost.rows(); ++r) sum += cost(r, cols[static_cast<std::size_t>(r)]);
    best = std::min(best, sum);
  } while (std::next_permutation(cols.begin(), cols.end()));
  return best;
}

}  // namespace

TEST_CASE("likelihoods: the toy matrix of Figure 7.1 — nearest neighbour picks the wrong style, the likelihood the right one") {
  // Shapes s0f0, s1f0, s0f1, s1f1, s0f2, s1f2; the query is s1f2 (the knobby circle).
  Eigen::MatrixXd d(6, 6);
  d << 0, 0.3, 2.2, 2.4, 3.5, 3.7,  //
      0.3, 0, 2.3, 2.2, 3.8, 3.6,   //
      2.2, 2.3, 0, 0.2, 4.0, 4.4,   //
      2.4, 2.2, 0.2, 0, 4.3, 3.8,   //
      3.5, 3.8, 4.0, 4.3, 0, 0.4,   //
      3.7, 3.6, 4.4, 3.8, 0.4, 0;
  const std::vector<ShapeLabel> training = {{0, 0}, {1, 0}, {0, 1}, {1, 1}, {0, 2}};
  const Eigen::VectorXd to_training = d.row(5).head(5).transpose();
  Eigen::Index nearest = 0;
  to_training.minCoeff(&nearest);
  CHECK(training[static_cast<std::size_t>(nearest)].style == 0);  // the plain circle
  auto l = label_likelihoods(to_training, training, 2, 3);
  REQUIRE(l.ok());
  CHECK(argmax(l->style) == 1);
  // Hand computation: f0 gives (3.7 − 3.6)·2 = 0.2, f1 gives (4.4 − 3.8)·2 = 1.2 for s1.
  CHECK(l->style(1) == doctest::Approx(0.5 * (0.2 + 1.2) + 1.2));
  CHECK(l->style(0) == doctest::Approx(-(0.5 * (0.2 + 1.2)) - 0.2));
  CHECK(argmax(l->function) == 2);
  CHECK(l->style_determined[0]);
  CHECK(l->function_determined[2]);
}

TEST_CASE("likelihoods: zero and undetermined where the training set cannot say") {
  // Styles 0 and 1 are told apart within function 0; no training shape has style 2.
  const std::vector<ShapeLabel> training = {{0, 0}, {1, 0}, {0, 1}};
  auto l = label_likelihoods(Eigen::Vector3d(1.0, 2.0, 1.5), training, 3, 2);
  REQUIRE(l.ok());
  CHECK(l->style_determined[0]);
  CHECK(l->style_determined[1]);
  CHECK_FALSE(l->style_determined[2]);
  CHECK(l->style(2) == 0.0);
  CHECK(l->style(0) > l->style(1));
  CHECK_FALSE(l->style_by_neighbour);
  CHECK_FALSE(l->function_by_neighbour);
}

TEST_CASE("likelihoods: where §7.2.1 determines no label of a side, the nearest neighbour's distance scores it") {
  // One training style: the styles cannot be told apart by §7.2.1, the functions can.
  const std::vector<ShapeLabel> one_style = {{0, 0}, {0, 1}, {0, 2}};
  auto l = label_likelihoods(Eigen::Vector3d(0.3, 0.1, 0.5), one_style, 2, 3);
  REQUIRE(l.ok());
  CHECK(l->style_by_neighbour);
  CHECK(l->style_determined[0]);
  CHECK_FALSE(l->style_determined[1]);  // no training shape carries style 1
  CHECK(l->style(0) == doctest::Approx(-0.1));
  CHECK_FALSE(l->function_by_neighbour);
  // Style 0's partials for function 1: 0.3 − 0.1 and 0.5 − 0.1 → (mean + min) = 0.5, one group → 2 · 0.5.
  CHECK(l->function(1) == doctest::Approx(1.0));
  CHECK(argmax(l->function) == 1);
  // One shape per style and function: neither side is defined; both fall back.
  const std::vector<ShapeLabel> diagonal = {{0, 0}, {1, 1}};
  auto both = label_likelihoods(Eigen::Vector2d(0.7, 0.2), diagonal, 2, 2);
  REQUIRE(both.ok());
  CHECK(both->style_by_neighbour);
  CHECK(both->function_by_neighbour);
  CHECK(argmax(both->style) == 1);
  CHECK(argmax(both->function) == 1);
  CHECK(both->function(0) == doctest::Approx(-0.7));
}

TEST_CASE("likelihoods: Lemma 7.2 — random metrics with the diagonal property always yield the true labels") {
  Rng rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    const int styles = 2 + static_cast<int>(rng.next_u64() % 8), functions = 2 + static_cast<int>(rng.next_u64() % 5);
    const Eigen::MatrixXd d = diagonal_property_metric(styles, functions, rng);
    const std::vector<ShapeLabel> truth = grid_labels(styles, functions);
    const int ts = static_cast<int>(rng.next_u64() % styles), tf = static_cast<int>(rng.next_u64() % functions);
    const std::vector<ShapeLabel> known = one_style_one_function(truth, ts, tf);
    std::vector<int> train;
    std::vector<ShapeLabel> train_labels;
    for (int i = 0; i < styles * functions; ++i) {
      if (known[static_cast<std::size_t>(i)].complete()) train.push_back(i), train_labels.push_back(known[static_cast<std::size_t>(i)]);
    }
    for (int x = 0; x < styles * functions; ++x) {
      if (known[static_cast<std::size_t>(x)].complete()) continue;
      Eigen::VectorXd row(static_cast<Eigen::Index>(train.size()));
      for (std::size_t t = 0; t < train.size(); ++t) row(static_cast<Eigen::Index>(t)) = d(x, train[t]);
      auto l = label_likelihoods(row, train_labels, styles, functions);
      REQUIRE(l.ok());
      CHECK(argmax(l->style) == truth[static_cast<std::size_t>(x)].style);
      CHECK(argmax(l->function) == truth[static_cast<std::size_t>(x)].function);
    }
    auto single = sort_shapes(d, known, styles, functions);
    REQUIRE(single.ok());
    CHECK(mismatches(single->labels, truth) == 0);
    if (trial % 10 == 0) {
      auto multi = sort_shapes(d, known, styles, functions, {.multistep = true});
      REQUIRE(multi.ok());
      CHECK(mismatches(multi->labels, truth) == 0);
    }
  }
}

TEST_CASE("assignment: equals brute force on random rectangular cases up to 8") {
  Rng rng(3);
  for (int trial = 0; trial < 300; ++trial) {
    const int rows = 1 + static_cast<int>(rng.next_u64() % 8), cols = rows + static_cast<int>(rng.next_u64() % (9 - rows));
    Eigen::MatrixXd cost(rows, cols);
    for (int r = 0; r < rows; ++r) {
      for (int c = 0; c < cols; ++c) cost(r, c) = trial % 3 == 0 ? std::floor(rng.uniform(-5, 5)) : rng.uniform(-10, 10);  // ties too
    }
    auto a = solve_assignment(cost);
    REQUIRE(a.ok());
    CHECK(a->cost == doctest::Approx(brute_force_assignment(cost)).epsilon(1e-12));
    std::vector<int> used = a->column_of_row;
    std::sort(used.begin(), used.end());
    CHECK(std::adjacent_find(used.begin(), used.end()) == used.end());
    CHECK(used.front() >= 0);
    // The transposed problem leaves cols − rows columns unassigned and has the same optimum.
    auto t = solve_assignment(cost.transpose());
    REQUIRE(t.ok());
    CHECK(t->cost == doctest::Approx(a->cost).epsilon(1e-12));
    CHECK(std::count(t->column_of_row.begin(), t->column_of_row.end(), -1) == cols - rows);
  }
}

TEST_CASE("assignment: a planted permutation at n = 1000 and bad input") {
  Rng rng(5);
  const int n = 1000;
  std::vector<int> perm(n);
  std::iota(perm.begin(), perm.end(), 0);
  for (int i = n - 1; i > 0; --i) std::swap(perm[static_cast<std::size_t>(i)], perm[rng.next_u64() % static_cast<std::uint64_t>(i + 1)]);
  Eigen::MatrixXd cost(n, n);
  for (int r = 0; r < n; ++r) {
    for (int c = 0; c < n; ++c) cost(r, c) = c == perm[static_cast<std::size_t>(r)] ? rng.uniform(0, 1) : rng.uniform(1.01, 50);
  }
  auto a = solve_assignment(cost);
  REQUIRE(a.ok());
  CHECK(a->column_of_row == perm);
  cost(3, 4) = std::nan("");
  CHECK(solve_assignment(cost).status().code() == ErrorCode::kInvalidArgument);
  CHECK(solve_assignment(Eigen::MatrixXd(0, 3))->column_of_row.empty());
}

TEST_CASE("sorting: multi-step repairs a planted swap that single-step makes") {
  // A diagonal-property metric where two queries of one function, x and y, have exchanged
  // distances to the training shapes only: single-step swaps their labels; their distances
  // to the other queries still tell the truth, which the multi-step loop uses.
  int repaired = 0, trials = 0;
  Rng rng(11);
  for (int trial = 0; trial < 20; ++trial) {
    const int styles = 6, functions = 4;
    Eigen::MatrixXd d = diagonal_property_metric(styles, functions, rng);
    const std::vector<ShapeLabel> truth = grid_labels(styles, functions);
    const std::vector<ShapeLabel> known = one_style_one_function(truth, 0, 0);
    const int x = 2 * functions + 2, y = 4 * functions + 2;  // (2, 2) and (4, 2)
    for (int t = 0; t < styles * functions; ++t) {
      if (!known[static_cast<std::size_t>(t)].complete()) continue;
      std::swap(d(x, t), d(y, t));
      d(t, x) = d(x, t);
      d(t, y) = d(y, t);
    }
    auto single = sort_shapes(d, known, styles, functions);
    REQUIRE(single.ok());
    if (mismatches(single->labels, truth) == 0) continue;  // the swap did not fool single-step
    ++trials;
    auto multi = sort_shapes(d, known, styles, functions, {.multistep = true});
    REQUIRE(multi.ok());
    CHECK(mismatches(multi->labels, truth) <= mismatches(single->labels, truth));
    repaired += mismatches(multi->labels, truth) == 0;
    CHECK(multi->added.size() + 1 == static_cast<std::size_t>(multi->steps));
  }
  MESSAGE("planted swaps: ", repaired, " of ", trials, " repaired");
  REQUIRE(trials >= 10);
  CHECK(repaired >= trials * 3 / 4);
}

TEST_CASE("sorting: a known function restricts the labels a query may get — bad input is refused") {
  Rng rng(2);
  const Eigen::MatrixXd d = diagonal_property_metric(3, 3, rng);
  std::vector<ShapeLabel> known = one_style_one_function(grid_labels(3, 3), 0, 0);
  known[4] = {kUnknownLabel, 1};  // shape (1, 1) with only its function known
  auto r = sort_shapes(d, known, 3, 3);
  REQUIRE(r.ok());
  CHECK(r->labels[4].function == 1);
  CHECK(r->labels == grid_labels(3, 3));
  std::vector<ShapeLabel> duplicate = known;
  duplicate[5] = {0, 0};
  CHECK(sort_shapes(d, duplicate, 3, 3).status().code() == ErrorCode::kInvalidArgument);
  CHECK(sort_shapes(d.topLeftCorner(8, 8), known, 3, 3).status().code() == ErrorCode::kInvalidArgument);
  Eigen::MatrixXd bad = d;
  bad(1, 2) = INFINITY;
  CHECK(sort_shapes(bad, known, 3, 3).status().code() == ErrorCode::kInvalidArgument);
  known[0] = {5, 0};
  CHECK(sort_shapes(d, known, 3, 3).status().code() == ErrorCode::kInvalidArgument);
}

TEST_CASE("sorting: a new style sorted into a one-style training set's functions — a batch with no free label is refused") {
  Rng rng(5);
  const int styles = 2, functions = 4;
  const Eigen::MatrixXd d = diagonal_property_metric(styles, functions, rng);
  const std::vector<ShapeLabel> truth = grid_labels(styles, functions);
  // Training: style 0 whole; queries: style 1 with the style known, the functions not.
  std::vector<ShapeLabel> known = truth;
  for (int f = 0; f < functions; ++f) known[static_cast<std::size_t>(functions + f)] = {1, kUnknownLabel};
  for (bool multistep : {false, true}) {
    CAPTURE(multistep);
    auto r = sort_shapes(d, known, styles, functions, {.multistep = multistep});
    REQUIRE(r.ok());
    CHECK(r->labels == truth);
    for (int f = 0; f < functions; ++f) {
      CHECK_FALSE(r->style_by_neighbour[static_cast<std::size_t>(functions + f)]);  // the style was given
    }
  }
  // The same queries without their style: the training set has taken every label of its one
  // style, and no query may be left without a label.
  std::vector<ShapeLabel> unknown_style = known;
  for (int f = 0; f < functions; ++f) unknown_style[static_cast<std::size_t>(functions + f)] = {};
  auto refused = sort_shapes(d, unknown_style, 1, functions);
  CHECK(refused.status().code() == ErrorCode::kInvalidArgument);
  CHECK(refused.status().message().find("4 of 4 shapes cannot get a label") != std::string::npos);
}

TEST_CASE("diagonal cost: Definition 7.3 by hand") {
  Eigen::MatrixXd d(3, 3);
  d << 0, 1, 2, 1, 0, 4, 2, 4, 0;
  // (0,0)–(0,1) share the style, (0,0)–(1,0) the function, (0,1)–(1,0) share nothing.
  const std::vector<ShapeLabel> labels = {{0, 0}, {0, 1}, {1, 0}};
  CHECK(diagonal_cost(d, labels) == doctest::Approx((1.0 + 2.0) / 2.0));
  CHECK(std::isnan(diagonal_cost(d, std::vector<ShapeLabel>{{0, 0}, {1, 1}, {}})));
}

namespace {

/// Shapes of styles × functions as latent vectors style_s + function_f + noise; `copy_of`
/// makes style s a copy of another (a mirror image, with its own noise).
Eigen::MatrixXd latent_metric(int styles, int functions, const std::vector<int>& copy_of, double style_scale, double noise, Rng& rng,
                              int dims = 6) {
  std::vector<Eigen::VectorXd> style(static_cast<std::size_t>(styles)), function(static_cast<std::size_t>(functions));
  auto random_vector = [&](double scale) {
    Eigen::VectorXd v(dims);
    for (int i = 0; i < dims; ++i) v(i) = scale * rng.normal();
    return v;
  };
  for (int s = 0; s < styles; ++s) style[static_cast<std::size_t>(s)] = copy_of[static_cast<std::size_t>(s)] >= 0 ? style[static_cast<std::size_t>(copy_of[static_cast<std::size_t>(s)])] : random_vector(style_scale);
  for (auto& f : function) f = random_vector(1.0);
  std::vector<Eigen::VectorXd> shape;
  for (int s = 0; s < styles; ++s) {
    for (int f = 0; f < functions; ++f) shape.push_back(style[static_cast<std::size_t>(s)] + function[static_cast<std::size_t>(f)] + random_vector(noise));
  }
  const int n = styles * functions;
  Eigen::MatrixXd d(n, n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) d(i, j) = (shape[static_cast<std::size_t>(i)] - shape[static_cast<std::size_t>(j)]).norm();
  }
  return d;
}

}  // namespace

TEST_CASE("consistency: a style-consistent metric has a lower TCF than a random one, and D_f beats the best single metric") {
  Rng rng(19);
  const int styles = 8, functions = 5, n = styles * functions;
  const std::vector<ShapeLabel> labels = grid_labels(styles, functions);
  const std::vector<int> no_copies(styles, -1);
  // Five noisy views of one latent style structure, and one metric of pure noise.
  std::vector<Eigen::MatrixXd> metrics;
  const Eigen::MatrixXd base = latent_metric(styles, functions, no_copies, 1.0, 0.0, rng);
  for (int k = 0; k < 5; ++k) metrics.push_back(base + random_symmetric(n, rng, 0.0, 1.5));
  metrics.push_back(random_symmetric(n, rng, 0.5, 3.0));
  std::vector<double> tcf;
  for (const auto& m : metrics) tcf.push_back(total_consistency(function_consistency(m, labels, functions)));
  CHECK(tcf.back() > 1.2 * *std::max_element(tcf.begin(), tcf.end() - 1));
  CHECK(total_consistency(function_consistency(base, labels, functions)) < 0.5 * tcf[0]);
  auto w = consistency_weights(metrics, labels, functions);
  REQUIRE(w.ok());
  CHECK(w->consistency_defined);
  CHECK(w->weight(5) * w->sigma(5) < w->weight(0) * w->sigma(0));  // the random metric is weighted down
  auto combined = combine_metrics(metrics, *w);
  REQUIRE(combined.ok());
  const double tcf_combined = total_consistency(function_consistency(*combined, labels, functions));
  CHECK(tcf_combined <= *std::min_element(tcf.begin(), tcf.end()));
  // cs is symmetric with a zero diagonal, NaN where there are too few style pairs.
  const Eigen::MatrixXd cs = function_consistency(metrics[0], labels, functions);
  CHECK((cs - cs.transpose()).cwiseAbs().maxCoeff() == 0.0);
  CHECK(cs.diagonal().isZero());
  const std::vector<ShapeLabel> two_styles(labels.begin(), labels.begin() + 2 * functions);
  CHECK(std::isnan(total_consistency(function_consistency(metrics[0].topLeftCorner(2 * functions, 2 * functions), two_styles, functions))));
}

TEST_CASE("consistency weights: equal weights when no TCF is defined — bad input refused") {
  std::vector<Eigen::MatrixXd> metrics = {Eigen::MatrixXd::Ones(3, 3) - Eigen::MatrixXd::Identity(3, 3)};
  const std::vector<ShapeLabel> labels = {{0, 0}, {1, 0}, {2, 1}};
  auto w = consistency_weights(metrics, labels, 2);
  REQUIRE(w.ok());
  CHECK_FALSE(w->consistency_defined);
  CHECK(w->weight(0) == doctest::Approx(std::exp(-2.0)));
  metrics[0](0, 1) = NAN;
  CHECK(consistency_weights(metrics, labels, 2).status().code() == ErrorCode::kInvalidArgument);
  CHECK(consistency_weights(std::vector<Eigen::MatrixXd>{Eigen::MatrixXd::Zero(3, 3)}, labels, 2).status().code() ==
        ErrorCode::kDegenerateInput);
  auto with_flat = consistency_weights(std::vector<Eigen::MatrixXd>{metrics[0].cwiseMax(0.0).eval(), Eigen::MatrixXd::Zero(3, 3)}, labels, 2);
  CHECK(with_flat.status().code() == ErrorCode::kInvalidArgument);  // metrics[0] holds a NaN
  metrics[0](0, 1) = 1.0;
  with_flat = consistency_weights(std::vector<Eigen::MatrixXd>{metrics[0], Eigen::MatrixXd::Zero(3, 3)}, labels, 2);
  REQUIRE(with_flat.ok());
  CHECK(with_flat->weight(1) == 0.0);
  CHECK(with_flat->weight(0) > 0.0);
  CHECK(combine_metrics(std::vector<Eigen::MatrixXd>{}, *with_flat).status().code() == ErrorCode::kInvalidArgument);
}

TEST_CASE("consistency weights: without a TCF each family of metrics weighs as one — with one, families change nothing") {
  // Three metrics of one family and one of its own, all with σ = 1 (off-diagonal ones).
  const Eigen::MatrixXd ones = Eigen::MatrixXd::Ones(3, 3) - Eigen::MatrixXd::Identity(3, 3);
  std::vector<Eigen::MatrixXd> metrics = {ones, ones, ones, ones};
  const std::vector<ShapeLabel> labels = {{0, 0}, {1, 0}, {2, 1}};
  const std::vector<int> families = {0, 0, 0, 1};
  auto w = consistency_weights(metrics, labels, 2, families);
  REQUIRE(w.ok());
  CHECK_FALSE(w->consistency_defined);
  for (int m = 0; m < 3; ++m) CHECK(w->weight(m) == doctest::Approx(std::exp(-2.0) / 3.0));
  CHECK(w->weight(3) == doctest::Approx(std::exp(-2.0)));
  // A member that cannot tell shapes apart (σ = 0) gets no weight and no share of its family's.
  metrics[2].setZero();
  w = consistency_weights(metrics, labels, 2, families);
  REQUIRE(w.ok());
  CHECK(w->weight(2) == 0.0);
  CHECK(w->weight(0) == doctest::Approx(std::exp(-2.0) / 2.0));
  CHECK(consistency_weights(metrics, labels, 2, std::vector<int>{0, 1}).status().code() == ErrorCode::kInvalidArgument);
  // With a defined TCF the weights are eq. 7.5's, families or not.
  Rng rng(5);
  const std::vector<ShapeLabel> grid = grid_labels(4, 3);
  const std::vector<int> no_copies(4, -1);
  const Eigen::MatrixXd base = latent_metric(4, 3, no_copies, 1.0, 0.0, rng);
  const std::vector<Eigen::MatrixXd> learned = {base + random_symmetric(12, rng, 0.0, 0.5), base + random_symmetric(12, rng, 0.0, 0.5),
                                                random_symmetric(12, rng, 0.5, 3.0)};
  auto plain = consistency_weights(learned, grid, 3), grouped = consistency_weights(learned, grid, 3, std::vector<int>{0, 0, 1});
  REQUIRE(plain.ok());
  REQUIRE(grouped.ok());
  REQUIRE(plain->consistency_defined);
  CHECK(plain->weight == grouped->weight);
}

TEST_CASE("replacement: a mirror copy of the patient's style is the top candidate for every missing function") {
  Rng rng(23);
  const int styles = 7, functions = 6;
  // Style 6 is the patient, a copy of library style 2.
  std::vector<int> copy_of(styles, -1);
  copy_of[6] = 2;
  const Eigen::MatrixXd d = latent_metric(styles, functions, copy_of, 0.4, 0.05, rng);
  const std::vector<ShapeLabel> all = grid_labels(styles, functions);
  const int library_size = 6 * functions;
  const std::vector<ShapeLabel> library(all.begin(), all.begin() + library_size);
  const Eigen::MatrixXd cs = function_consistency(d.topLeftCorner(library_size, library_size), library, functions);
  for (ReplacementStrategy strategy : {ReplacementStrategy::kAverage, ReplacementStrategy::kWeighted, ReplacementStrategy::kBest}) {
    for (int missing = 0; missing < functions; ++missing) {
      std::vector<int> patient_functions, patient_rows;
      for (int f = 0; f < functions; ++f) {
        if (f != missing) patient_functions.push_back(f), patient_rows.push_back(library_size + f);
      }
      Eigen::MatrixXd to_library(static_cast<Eigen::Index>(patient_rows.size()), library_size);
      for (std::size_t q = 0; q < patient_rows.size(); ++q) to_library.row(static_cast<Eigen::Index>(q)) = d.row(patient_rows[q]).head(library_size);
      auto ranked = rank_replacements(to_library, patient_functions, library, cs, missing, strategy);
      REQUIRE(ranked.ok());
      REQUIRE(ranked->size() == 6u);
      CHECK(ranked->front().style == 2);
      CHECK(ranked->front().library_index == 2 * functions + missing);
      CHECK(std::is_sorted(ranked->begin(), ranked->end(), [](auto& a, auto& b) { return a.score < b.score; }));
      auto truth = true_replacement_ranking(d.row(library_size + missing).head(library_size).transpose(), library, missing);
      REQUIRE(truth.ok());
      CHECK(truth->front().style == 2);
    }
  }
  // Bad input: the missing function present in the patient, wrong sizes, unknown names.
  const std::vector<int> with_missing = {0, 1};
  CHECK(rank_replacements(Eigen::MatrixXd::Ones(2, library_size), with_missing, library, cs, 1, ReplacementStrategy::kAverage)
            .status()
            .code() == ErrorCode::kInvalidArgument);
  CHECK(rank_replacements(Eigen::MatrixXd::Ones(1, 3), std::vector<int>{0}, library, cs, 1, ReplacementStrategy::kAverage).status().code() ==
        ErrorCode::kInvalidArgument);
  CHECK(parse_strategy("weighted").value() == ReplacementStrategy::kWeighted);
  CHECK(parse_strategy("nearest").status().code() == ErrorCode::kInvalidArgument);
}

namespace {

/// §7.2.1 by its definition, one target and one group at a time, for the style side (swap
/// the labels' roles for the function side): NaN where the likelihood is undetermined.
std::vector<double> style_likelihood_by_definition(const Eigen::VectorXd& d, const std::vector<ShapeLabel>& training, int styles, int functions) {
  std::vector<double> out(static_cast<std::size_t>(styles), std::nan(""));
  for (int j = 0; j < styles; ++j) {
    std::vector<double> per_group;
    for (int i = 0; i < functions; ++i) {
      double own = std::numeric_limits<double>::infinity();
      for (std::size_t t = 0; t < training.size(); ++t) {
        if (training[t].function == i && training[t].style == j) own = std::min(own, d(static_cast<Eigen::Index>(t)));
      }
      std::vector<double> partials;
      for (std::size_t t = 0; t < training.size(); ++t) {
        if (training[t].function == i && training[t].style >= 0 && training[t].style != j && std::isfinite(own)) {
          partials.push_back(d(static_cast<Eigen::Index>(t)) - own);
        }
      }
      if (partials.empty()) continue;
      per_group.push_back(std::accumulate(partials.begin(), partials.end(), 0.0) / static_cast<double>(partials.size()) +
                          *std::min_element(partials.begin(), partials.end()));
    }
    if (per_group.empty()) continue;
    out[static_cast<std::size_t>(j)] = std::accumulate(per_group.begin(), per_group.end(), 0.0) / static_cast<double>(per_group.size()) +
                                       *std::max_element(per_group.begin(), per_group.end());
  }
  return out;
}

}  // namespace

TEST_CASE("likelihoods: equal §7.2.1's definition on random training sets with repeated, partial and missing labels") {
  Rng rng(17);
  for (int trial = 0; trial < 300; ++trial) {
    const int styles = 1 + static_cast<int>(rng.below(6)), functions = 1 + static_cast<int>(rng.below(6));
    const int n = 1 + static_cast<int>(rng.below(30));
    std::vector<ShapeLabel> training;
    for (int t = 0; t < n; ++t) {
      // Mostly complete labels, some repeated; a few with one side unknown (ignored by §7.2.1).
      ShapeLabel l{static_cast<int>(rng.below(static_cast<std::uint64_t>(styles))),
                   static_cast<int>(rng.below(static_cast<std::uint64_t>(functions)))};
      if (rng.uniform() < 0.1) (rng.uniform() < 0.5 ? l.style : l.function) = kUnknownLabel;
      training.push_back(l);
    }
    Eigen::MatrixXd rows(4, n);
    for (Eigen::Index i = 0; i < rows.size(); ++i) rows.data()[i] = trial % 4 == 0 ? std::floor(rng.uniform(0, 4)) : rng.uniform(0, 10);  // ties too
    auto batch = label_likelihoods_per_row(rows, training, styles, functions);
    REQUIRE(batch.ok());
    REQUIRE(batch->size() == 4);
    std::vector<ShapeLabel> swapped;
    for (const ShapeLabel& l : training) swapped.push_back({l.function, l.style});
    for (Eigen::Index r = 0; r < rows.rows(); ++r) {
      const Eigen::VectorXd d = rows.row(r).transpose();
      auto one = label_likelihoods(d, training, styles, functions);
      REQUIRE(one.ok());
      const Likelihoods& l = (*batch)[static_cast<std::size_t>(r)];
      CHECK(l.style == one->style);  // the batch form is the single form, exactly
      CHECK(l.function == one->function);
      CHECK(l.style_determined == one->style_determined);
      const std::vector<double> style = style_likelihood_by_definition(d, training, styles, functions);
      const std::vector<double> function = style_likelihood_by_definition(d, swapped, functions, styles);
      for (int j = 0; j < styles && !l.style_by_neighbour; ++j) {
        CHECK(l.style_determined[static_cast<std::size_t>(j)] == !std::isnan(style[static_cast<std::size_t>(j)]));
        if (!std::isnan(style[static_cast<std::size_t>(j)])) CHECK(l.style(j) == doctest::Approx(style[static_cast<std::size_t>(j)]).epsilon(1e-12));
      }
      for (int j = 0; j < functions && !l.function_by_neighbour; ++j) {
        CHECK(l.function_determined[static_cast<std::size_t>(j)] == !std::isnan(function[static_cast<std::size_t>(j)]));
        if (!std::isnan(function[static_cast<std::size_t>(j)])) {
          CHECK(l.function(j) == doctest::Approx(function[static_cast<std::size_t>(j)]).epsilon(1e-12));
        }
      }
    }
  }
  CHECK(label_likelihoods_per_row(Eigen::MatrixXd::Zero(2, 3), std::vector<ShapeLabel>(2, {0, 0}), 1, 1).status().code() ==
        ErrorCode::kInvalidArgument);
  Eigen::MatrixXd bad = Eigen::MatrixXd::Ones(2, 2);
  bad(1, 0) = std::nan("");
  CHECK(label_likelihoods_per_row(bad, std::vector<ShapeLabel>(2, {0, 0}), 1, 1).status().code() == ErrorCode::kInvalidArgument);
}

TEST_CASE("sorting: multi-step labels, costs and added order do not depend on the thread count") {
  Rng rng(23);
  int looped = 0;  // trials where the loop added shapes (others stop at the first step)
  for (int trial = 0; trial < 6; ++trial) {
    const int styles = 4 + trial % 3, functions = 3 + trial % 2;
    Eigen::MatrixXd d = diagonal_property_metric(styles, functions, rng);
    for (Eigen::Index a = 0; a < d.rows(); ++a) {  // noise, so that single-step makes mistakes to repair
      for (Eigen::Index b = 0; b < a; ++b) d(a, b) = d(b, a) = d(a, b) + rng.uniform(0, 0.6);
    }
    const std::vector<ShapeLabel> known = one_style_one_function(grid_labels(styles, functions), trial % styles, 0);
    auto one = sort_shapes(d, known, styles, functions, {.multistep = true, .threads = 1});
    REQUIRE(one.ok());
    looped += one->steps > 1;
    for (unsigned threads : {2u, 3u, 0u}) {
      CAPTURE(threads);
      auto many = sort_shapes(d, known, styles, functions, {.multistep = true, .threads = threads});
      REQUIRE(many.ok());
      CHECK(many->labels == one->labels);
      CHECK(many->cost == one->cost);
      CHECK(many->added == one->added);
    }
  }
  CHECK(looped >= 4);
}
