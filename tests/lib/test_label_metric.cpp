// The function and style metrics learned from labelled shapes (label_metric.h) and the
// likelihoods and sorting that read one distance per side (style.h), on constructed metrics
// whose information is known: one orders the functions, one the styles, one is noise.
#include <cmath>
#include <vector>

#include <doctest/doctest.h>

#include "turnstyle/base/random.h"
#include "turnstyle/decide/label_metric.h"
#include "turnstyle/decide/style.h"

using namespace turnstyle;

namespace {

constexpr int kStyles = 4, kFunctions = 5;

std::vector<ShapeLabel> grid() {
  std::vector<ShapeLabel> labels;
  for (int s = 0; s < kStyles; ++s) {
    for (int f = 0; f < kFunctions; ++f) labels.push_back({s, f});
  }
  return labels;
}

/// d(i, j) = |key_i − key_j| + noise · |u_ij| (symmetric, zero diagonal).
Eigen::MatrixXd metric_of(const std::vector<double>& key, double noise, std::uint64_t seed) {
  const auto n = static_cast<Eigen::Index>(key.size());
  Rng rng(seed);
  Eigen::MatrixXd d = Eigen::MatrixXd::Zero(n, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = i + 1; j < n; ++j) d(i, j) = d(j, i) = std::abs(key[static_cast<std::size_t>(i)] - key[static_cast<std::size_t>(j)]) + noise * std::abs(rng.normal());
  }
  return d;
}

/// Three metrics over the grid: the function's number, the style's number, noise alone.
std::vector<Eigen::MatrixXd> three_metrics(const std::vector<ShapeLabel>& labels) {
  std::vector<double> by_function, by_style, none(labels.size(), 0.0);
  for (const ShapeLabel& l : labels) by_function.push_back(l.function), by_style.push_back(l.style);
  return {metric_of(by_function, 1.0, 1), metric_of(by_style, 1.0, 2), metric_of(none, 1.0, 3)};
}

/// A metric's weight in units of its σ (what it contributes to the side's distance).
double share(const SideMetric& side, const ConsistencyWeights& fallback, Eigen::Index k) { return side.weight(k) * fallback.sigma(k); }

}  // namespace

TEST_CASE("label metric: the function side weighs the metric that orders the functions, the style side the one that orders the styles") {
  const std::vector<ShapeLabel> labels = grid();
  const std::vector<Eigen::MatrixXd> metrics = three_metrics(labels);
  auto fallback = consistency_weights(metrics, labels, kFunctions);
  REQUIRE(fallback.ok());
  auto learned = learn_label_metric(metrics, labels, *fallback);
  REQUIRE(learned.ok());
  const SideMetric& f = learned->function;
  const SideMetric& s = learned->style;
  REQUIRE(f.learned);
  REQUIRE(s.learned);
  // 20 shapes: each anchor has 3 same-function shapes of other styles, each with 4 negatives.
  CHECK(f.triples == 20 * 3 * 4);
  CHECK(s.triples == 20 * 4 * 3);
  CHECK(f.references == kStyles);
  CHECK(s.references == kFunctions);
  // Against D_f, each side moves weight to its informative metric and orders more triples.
  CHECK(share(f, *fallback, 0) / share(f, *fallback, 1) > fallback->weight(0) / fallback->weight(1));
  CHECK(share(f, *fallback, 0) / share(f, *fallback, 2) > fallback->weight(0) / fallback->weight(2));
  CHECK(share(s, *fallback, 1) / share(s, *fallback, 0) > fallback->weight(1) / fallback->weight(0));
  CHECK(share(s, *fallback, 1) / share(s, *fallback, 2) > fallback->weight(1) / fallback->weight(2));
  CHECK(f.rate > f.fallback_rate);
  CHECK(s.rate > s.fallback_rate);
  // Without the pull towards D_f the informative metric dominates its side.
  auto free = learn_label_metric(metrics, labels, *fallback, {.shrinkage = 0.0});
  REQUIRE(free.ok());
  CHECK(share(free->function, *fallback, 0) > 2 * (share(free->function, *fallback, 1) + share(free->function, *fallback, 2)));
  CHECK(share(free->style, *fallback, 1) > 2 * (share(free->style, *fallback, 0) + share(free->style, *fallback, 2)));
  // Each side on D_f's scale: the median training distance is D_f's.
  auto median = [&](const Eigen::VectorXd& w) {
    std::vector<double> v;
    for (Eigen::Index i = 0; i < 20; ++i) {
      for (Eigen::Index j = i + 1; j < 20; ++j) v.push_back(w(0) * metrics[0](i, j) + w(1) * metrics[1](i, j) + w(2) * metrics[2](i, j));
    }
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
    return v[v.size() / 2];
  };
  CHECK(median(f.weight) == doctest::Approx(median(fallback->weight)).epsilon(1e-9));
  CHECK(median(s.weight) == doctest::Approx(median(fallback->weight)).epsilon(1e-9));
  // The stronger the pull towards D_f, the closer the weights stay to it.
  auto pulled = learn_label_metric(metrics, labels, *fallback, {.shrinkage = 100.0});
  REQUIRE(pulled.ok());
  const double fallback_ratio = fallback->weight(0) / fallback->weight(1);
  CHECK(std::abs(pulled->function.weight(0) / pulled->function.weight(1) - fallback_ratio) <
        std::abs(f.weight(0) / f.weight(1) - fallback_ratio));
}

TEST_CASE("label metric: nothing is learned from one style or from too few triples, and bad input is refused") {
  std::vector<ShapeLabel> one_style;
  for (int f = 0; f < kFunctions; ++f) one_style.push_back({0, f});
  const std::vector<Eigen::MatrixXd> metrics = three_metrics(one_style);
  auto fallback = consistency_weights(metrics, one_style, kFunctions);
  REQUIRE(fallback.ok());
  auto learned = learn_label_metric(metrics, one_style, *fallback);
  REQUIRE(learned.ok());
  CHECK_FALSE(learned->function.learned);  // no function shared by two styles
  CHECK(learned->function.triples == 0);
  CHECK(learned->function.weight == fallback->weight);
  CHECK_FALSE(learned->style.learned);  // no function in a second style to compare against
  CHECK_FALSE(learned->learned());

  const std::vector<ShapeLabel> labels = grid();
  const std::vector<Eigen::MatrixXd> grid_metrics = three_metrics(labels);
  auto grid_fallback = consistency_weights(grid_metrics, labels, kFunctions);
  REQUIRE(grid_fallback.ok());
  auto few = learn_label_metric(grid_metrics, labels, *grid_fallback, {.min_triples = 1000});
  REQUIRE(few.ok());
  CHECK_FALSE(few->function.learned);
  CHECK(few->function.triples == 240);

  std::vector<ShapeLabel> incomplete = labels;
  incomplete[3].function = kUnknownLabel;
  CHECK(learn_label_metric(grid_metrics, incomplete, *grid_fallback).status().code() == ErrorCode::kInvalidArgument);
  ConsistencyWeights short_weights = *grid_fallback;
  short_weights.weight.conservativeResize(2);
  CHECK(learn_label_metric(grid_metrics, labels, short_weights).status().code() == ErrorCode::kInvalidArgument);
  std::vector<Eigen::MatrixXd> bad = grid_metrics;
  bad[1](2, 3) = std::nan("");
  CHECK(learn_label_metric(bad, labels, *grid_fallback).status().code() == ErrorCode::kInvalidArgument);
}

TEST_CASE("side distances: the side's weighted sum of the metrics, and a side whose weights do not fit the metrics is refused") {
  const std::vector<ShapeLabel> labels = grid();
  const std::vector<Eigen::MatrixXd> metrics = three_metrics(labels);
  SideMetric side;
  side.weight = Eigen::Vector3d(0.5, 0.0, 2.0);
  auto d = side_distances(metrics, side);
  REQUIRE(d.ok());
  CHECK((*d - (0.5 * metrics[0] + 2.0 * metrics[2])).cwiseAbs().maxCoeff() < 1e-12);
  SideMetric two = side;
  two.weight.conservativeResize(2);
  CHECK(side_distances(metrics, two).status().code() == ErrorCode::kInvalidArgument);
  std::vector<Eigen::MatrixXd> ragged = metrics;
  ragged[2].conservativeResize(ragged[2].rows() - 1, ragged[2].cols());
  CHECK(side_distances(ragged, side).status().code() == ErrorCode::kInvalidArgument);
  CHECK(side_distances({}, SideMetric{}).status().code() == ErrorCode::kInvalidArgument);
}

TEST_CASE("label metric: one set plus one function known compare against one reference set, and nothing is learned from them") {
  // The chess protocol's training set on 8 sets × 5 functions: set 0 whole and function 0 of
  // every set. Function triples (a pawn, set 0's pawn, another piece of set 0) exist, but all
  // against set 0; style triples all against the pawns.
  std::vector<ShapeLabel> known;
  for (int f = 0; f < kFunctions; ++f) known.push_back({0, f});
  for (int st = 1; st < 8; ++st) known.push_back({st, 0});
  std::vector<double> by_function, by_style;
  for (const ShapeLabel& l : known) by_function.push_back(l.function), by_style.push_back(l.style);
  const std::vector<Eigen::MatrixXd> metrics = {metric_of(by_function, 1.0, 4), metric_of(by_style, 1.0, 5)};
  auto fallback = consistency_weights(metrics, known, kFunctions);
  REQUIRE(fallback.ok());
  auto learned = learn_label_metric(metrics, known, *fallback);
  REQUIRE(learned.ok());
  CHECK(learned->function.triples == 7 * 4);
  CHECK(learned->function.references == 1);
  CHECK(learned->style.triples == 4 * 7);
  CHECK(learned->style.references == 1);
  CHECK_FALSE(learned->learned());
  CHECK(learned->function.weight == fallback->weight);
  auto allowed = learn_label_metric(metrics, known, *fallback, {.min_references = 1});
  REQUIRE(allowed.ok());
  CHECK(allowed->function.learned);
  CHECK(allowed->style.learned);
}

TEST_CASE("carried label metric: a corpus's sides in σ units on new shapes, whatever each metric's scale there, and D_f where it learned nothing") {
  const std::vector<ShapeLabel> labels = grid();
  const std::vector<Eigen::MatrixXd> corpus = three_metrics(labels);
  auto corpus_df = consistency_weights(corpus, labels, kFunctions);
  REQUIRE(corpus_df.ok());
  auto prior = learn_label_metric(corpus, labels, *corpus_df);
  REQUIRE(prior.ok());
  REQUIRE(prior->function.learned);
  REQUIRE(prior->style.learned);
  // Carried to the corpus itself, each side is what was learned there.
  auto same = carry_label_metric(*prior, corpus_df->sigma, corpus, *corpus_df);
  REQUIRE(same.ok());
  CHECK(same->function.learned);
  CHECK(same->style.learned);
  CHECK((same->function.weight - prior->function.weight).norm() <= 1e-12 * prior->function.weight.norm());
  CHECK((same->style.weight - prior->style.weight).norm() <= 1e-12 * prior->style.weight.norm());
  // New shapes whose metrics come in other units (×10, ×1, ×0.1): σ's follow, and each
  // side's distances are the corpus side's. Reading the corpus's weights as they are fails this.
  const std::vector<double> unit = {10.0, 1.0, 0.1};
  std::vector<Eigen::MatrixXd> scaled;
  for (std::size_t k = 0; k < corpus.size(); ++k) scaled.push_back(unit[k] * corpus[k]);
  auto here = consistency_weights(scaled, std::vector<ShapeLabel>(labels.size()), kFunctions);
  REQUIRE(here.ok());
  auto carried = carry_label_metric(*prior, corpus_df->sigma, scaled, *here);
  REQUIRE(carried.ok());
  auto scale_of = [](const Eigen::MatrixXd& d) { return d.maxCoeff(); };
  for (auto [from, to] : {std::pair{&prior->function, &carried->function}, std::pair{&prior->style, &carried->style}}) {
    auto a = side_distances(corpus, *from), b = side_distances(scaled, *to);
    REQUIRE(a.ok());
    REQUIRE(b.ok());
    // Equal up to one factor (each is scaled to its own D_f's median): compare normalized.
    CHECK(((*a / scale_of(*a)) - (*b / scale_of(*b))).cwiseAbs().maxCoeff() < 1e-12);
  }
  // A side the corpus did not learn reads D_f here, and is not called learned.
  LabelMetric half = *prior;
  half.style = SideMetric{false, corpus_df->weight};
  auto partial = carry_label_metric(half, corpus_df->sigma, scaled, *here);
  REQUIRE(partial.ok());
  CHECK(partial->function.learned);
  CHECK_FALSE(partial->style.learned);
  CHECK(partial->style.weight == here->weight);
  // A prior of other metrics is refused.
  std::vector<Eigen::MatrixXd> two(scaled.begin(), scaled.begin() + 2);
  ConsistencyWeights here_two = *here;
  here_two.weight.conservativeResize(2);
  here_two.sigma.conservativeResize(2);
  CHECK(carry_label_metric(*prior, corpus_df->sigma, two, here_two).status().code() == ErrorCode::kInvalidArgument);
}

TEST_CASE("likelihoods and sorting with a distance per side: one matrix twice is the one-distance call, and each side reads only its own") {
  const std::vector<ShapeLabel> labels = grid();
  const std::vector<Eigen::MatrixXd> metrics = three_metrics(labels);
  const Eigen::MatrixXd& by_function = metrics[0];
  const Eigen::MatrixXd& by_style = metrics[1];
  std::vector<ShapeLabel> training(labels.begin() + 1, labels.end());  // shape 0 is the query
  const Eigen::VectorXd fd = by_function.row(0).tail(19).transpose(), sd = by_style.row(0).tail(19).transpose();
  auto one = label_likelihoods(fd, training, kStyles, kFunctions);
  auto twice = label_likelihoods(fd, fd, training, kStyles, kFunctions);
  REQUIRE(one.ok());
  REQUIRE(twice.ok());
  CHECK(one->function == twice->function);
  CHECK(one->style == twice->style);
  auto sides = label_likelihoods(fd, sd, training, kStyles, kFunctions);
  auto swapped_style = label_likelihoods(fd, Eigen::VectorXd(sd * 3.0 + Eigen::VectorXd::Ones(19)), training, kStyles, kFunctions);
  REQUIRE(sides.ok());
  REQUIRE(swapped_style.ok());
  CHECK(sides->function == one->function);           // the function side reads the function distances only
  CHECK(swapped_style->function == sides->function);
  CHECK(swapped_style->style != sides->style);        // the style side reads the style distances
  CHECK(most_likely(sides->function, sides->function_determined) == 0);
  CHECK(most_likely(sides->style, sides->style_determined) == 0);
  CHECK(label_likelihoods(fd, Eigen::VectorXd(sd.head(5)), training, kStyles, kFunctions).status().code() == ErrorCode::kInvalidArgument);

  // Sorting a style's shapes with the function metric for functions and the style metric for
  // styles gets every label; D_f of the noise alone does not.
  std::vector<ShapeLabel> known = labels;
  for (int f = 1; f < kFunctions; ++f) known[static_cast<std::size_t>(kFunctions + f)] = {};  // style 1 but its function 0
  for (int s = 0; s < kStyles; ++s) known[static_cast<std::size_t>(s * kFunctions + 2)] = {};
  auto sorted = sort_shapes(by_function, by_style, known, kStyles, kFunctions);
  REQUIRE(sorted.ok());
  CHECK(sorted->labels == labels);
  auto same = sort_shapes(by_function, by_function, known, kStyles, kFunctions);
  auto single = sort_shapes(by_function, known, kStyles, kFunctions);
  REQUIRE(same.ok());
  REQUIRE(single.ok());
  CHECK(same->labels == single->labels);
  CHECK(same->cost == single->cost);
  CHECK(sort_shapes(by_function, Eigen::MatrixXd(by_style.topLeftCorner(5, 5)), known, kStyles, kFunctions).status().code() ==
        ErrorCode::kInvalidArgument);
}
