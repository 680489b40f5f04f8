// Group decisions (group.h) on constructed models: single-step sorting from the members' cached
// likelihoods is sort_shapes' first step; a group's style restricts it; unavailable functions
// are never given; the three replacement strategies rank a constructed library differently.
#include <algorithm>
#include <limits>
#include <string>
#include <vector>

#include <doctest/doctest.h>

#include "turnstyle/base/random.h"
#include "turnstyle/decide/group.h"

using namespace turnstyle;

namespace {

/// Shapes (s, f) of 3 styles × 3 functions placed at style_vector(s) + function_vector(f) +
/// noise; D is the Euclidean distance. Style is the fainter signal, as in real sets.
struct Grid {
  std::vector<ShapeLabel> all;
  Eigen::MatrixXd d;
};

Grid grid(Rng& rng, double noise) {
  Grid g;
  std::vector<Eigen::Vector3d> points;
  for (int s = 0; s < 3; ++s) {
    for (int f = 0; f < 3; ++f) {
      g.all.push_back({s, f});
      Eigen::Vector3d p(0.3 * s, 0, 0);
      p += Eigen::Vector3d(0, f == 1 ? 1.0 : 0.0, f == 2 ? 1.0 : 0.0);
      points.push_back(p + noise * Eigen::Vector3d(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)));
    }
  }
  const auto n = static_cast<Eigen::Index>(points.size());
  g.d.resize(n, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < n; ++j) g.d(i, j) = (points[static_cast<std::size_t>(i)] - points[static_cast<std::size_t>(j)]).norm();
  }
  return g;
}

/// A model of the grid shapes `training` (indices) and the members for `queries`, classified
/// against it the way the processor does (D_f row, §7.2.1 likelihoods).
struct Setup {
  Model model;
  std::vector<GroupMember> members;
};

Setup setup(const Grid& g, const std::vector<int>& training, const std::vector<int>& queries) {
  Setup s;
  s.model.function_names = {"f0", "f1", "f2"};
  for (int t : training) {
    const ShapeLabel& l = g.all[static_cast<std::size_t>(t)];
    s.model.labels.push_back(l);
    s.model.paths.push_back("shape" + std::to_string(t));
    while (static_cast<int>(s.model.style_names.size()) <= l.style) s.model.style_names.push_back("s" + std::to_string(s.model.style_names.size()));
  }
  const int styles = static_cast<int>(s.model.style_names.size());
  const auto n = static_cast<Eigen::Index>(training.size());
  s.model.combined.resize(n, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < n; ++j) s.model.combined(i, j) = g.d(training[static_cast<std::size_t>(i)], training[static_cast<std::size_t>(j)]);
  }
  for (int q : queries) {
    GroupMember m;
    m.classification.distances.resize(n);
    for (Eigen::Index i = 0; i < n; ++i) m.classification.distances(i) = g.d(q, training[static_cast<std::size_t>(i)]);
    auto l = label_likelihoods(m.classification.distances, s.model.labels, styles, 3);
    REQUIRE(l.ok());
    m.classification.likelihoods = *l;
    s.members.push_back(std::move(m));
  }
  return s;
}

}  // namespace

TEST_CASE("group sort: single-step from the members' own likelihoods is sort_shapes' assignment, and right on a clean grid") {
  Rng rng(5);
  for (int trial = 0; trial < 20; ++trial) {
    const Grid g = grid(rng, trial == 0 ? 0.0 : 0.12);
    // The thesis's protocol: one style whole plus one function in every style; sort the rest.
    const std::vector<int> training = {0, 1, 2, 3, 6}, queries = {8, 4, 7, 5};  // out of order
    const Setup s = setup(g, training, queries);
    auto sorted = sort_group(s.model, s.members, {});
    REQUIRE(sorted.ok());
    // sort_shapes on the whole matrix, training shapes first.
    std::vector<int> order = training;
    order.insert(order.end(), queries.begin(), queries.end());
    Eigen::MatrixXd d(9, 9);
    for (int i = 0; i < 9; ++i) {
      for (int j = 0; j < 9; ++j) d(i, j) = g.d(order[static_cast<std::size_t>(i)], order[static_cast<std::size_t>(j)]);
    }
    std::vector<ShapeLabel> labels = s.model.labels;
    labels.resize(9, ShapeLabel{});
    auto reference = sort_shapes(d, labels, 3, 3);
    REQUIRE(reference.ok());
    for (std::size_t q = 0; q < queries.size(); ++q) {
      CHECK(sorted->labels[q] == reference->labels[training.size() + q]);
      CHECK(sorted->cost[q] == doctest::Approx(reference->cost[training.size() + q]));
    }
    if (trial == 0) {
      for (std::size_t q = 0; q < queries.size(); ++q) CHECK(sorted->labels[q] == g.all[static_cast<std::size_t>(queries[q])]);
    }
    // Multi-step with the members' distances given (as a session gathers them): sort_shapes'.
    GroupSortOptions multi;
    multi.sort.multistep = true;
    multi.member_distances = d.bottomRightCorner(4, 4);
    auto stepped = sort_group(s.model, s.members, multi);
    REQUIRE(stepped.ok());
    auto reference_multi = sort_shapes(d, labels, 3, 3, {.multistep = true});
    REQUIRE(reference_multi.ok());
    CHECK(stepped->steps == reference_multi->steps);
    for (std::size_t q = 0; q < queries.size(); ++q) CHECK(stepped->labels[q] == reference_multi->labels[training.size() + q]);
    // A pair it does not know it computes from the features — these constructed members have none.
    multi.member_distances(1, 0) = multi.member_distances(0, 1) = std::numeric_limits<double>::quiet_NaN();
    CHECK_FALSE(sort_group(s.model, s.members, multi).ok());
    // Labels are distinct and never one a training shape carries.
    for (std::size_t a = 0; a < queries.size(); ++a) {
      CHECK(std::find(s.model.labels.begin(), s.model.labels.end(), sorted->labels[a]) == s.model.labels.end());
      for (std::size_t b = a + 1; b < queries.size(); ++b) CHECK_FALSE(sorted->labels[a] == sorted->labels[b]);
    }
  }
}

TEST_CASE("group sort: a named group keeps its style, a new set joins the label space, unavailable functions are never given") {
  Rng rng(8);
  const Grid g = grid(rng, 0.0);
  // Style s1's two unknown pieces, as a group named "s1".
  {
    const Setup s = setup(g, {0, 1, 2, 3, 6}, {5, 4});
    GroupSortOptions o;
    o.style = "s1";
    auto sorted = sort_group(s.model, s.members, o);
    REQUIRE(sorted.ok());
    CHECK(sorted->labels[0] == ShapeLabel{1, 2});
    CHECK(sorted->labels[1] == ShapeLabel{1, 1});
    CHECK(sorted->style_names.size() == 3);
  }
  // A library of styles s0 and s1; style s2's pieces are a new set "new", out of order.
  const Setup lib = setup(g, {0, 1, 2, 3, 4, 5}, {8, 6, 7});
  GroupSortOptions o;
  o.style = "new";
  auto sorted = sort_group(lib.model, lib.members, o);
  REQUIRE(sorted.ok());
  REQUIRE(sorted->style_names.size() == 3);
  CHECK(sorted->style_names[2] == "new");
  CHECK(sorted->labels[0] == ShapeLabel{2, 2});
  CHECK(sorted->labels[1] == ShapeLabel{2, 0});
  CHECK(sorted->labels[2] == ShapeLabel{2, 1});
  // f1 unavailable (a missing tooth): two members get the two other functions.
  const Setup two = setup(g, {0, 1, 2, 3, 4, 5}, {8, 6});
  o.unavailable_functions = {1};
  sorted = sort_group(two.model, two.members, o);
  REQUIRE(sorted.ok());
  CHECK(sorted->labels[0] == ShapeLabel{2, 2});
  CHECK(sorted->labels[1] == ShapeLabel{2, 0});
  // Three members but two available functions: an error that counts, never a partial answer.
  auto too_many = sort_group(lib.model, lib.members, o);
  REQUIRE_FALSE(too_many.ok());
  CHECK(too_many.status().message().find("1 of 3 shapes cannot get a label") != std::string::npos);
  // assign_labels refuses what it cannot read: a likelihood per query, finite, weights ≥ 0.
  std::vector<Likelihoods> lik(2);
  for (Likelihoods& l : lik) l.style = l.function = Eigen::VectorXd::Zero(3);
  const std::vector<ShapeLabel> pool = {{0, 0}, {0, 1}}, known(2);
  CHECK(assign_labels(lik, known, pool).ok());
  CHECK_FALSE(assign_labels(std::span(lik).first(1), known, pool).ok());
  lik[1].function(0) = std::numeric_limits<double>::quiet_NaN();
  CHECK_FALSE(assign_labels(lik, known, pool).ok());
  lik[1].function(0) = 0;
  CHECK_FALSE(assign_labels(lik, known, pool, {.style_weight = -1}).ok());
  CHECK_FALSE(assign_labels(lik, known, std::span(pool).first(1)).ok());  // two queries, one label
  // Members not classified against this model, and an empty group, are refused.
  std::vector<GroupMember> foreign = lib.members;
  foreign[0].classification.distances.resize(2);
  CHECK_FALSE(sort_group(lib.model, foreign, {}).ok());
  CHECK_FALSE(sort_group(lib.model, std::vector<GroupMember>{}, {}).ok());
}

TEST_CASE("group replace: average, weighted and best rank a constructed library three different ways") {
  // Library: styles A, B, C with functions f0, f1, f2 (index = 3·style + function). The patient
  // has f0 and f1 and misses f2; f0 says more of f2 than f1 does (cs 0.8 against 1.2).
  Model model;
  model.style_names = {"A", "B", "C"};
  model.function_names = {"f0", "f1", "f2"};
  for (int s = 0; s < 3; ++s) {
    for (int f = 0; f < 3; ++f) {
      model.labels.push_back({s, f});
      model.paths.push_back(model.style_names[static_cast<std::size_t>(s)] + "_f" + std::to_string(f));
    }
  }
  model.function_consistency = Eigen::MatrixXd::Zero(3, 3);
  model.function_consistency(2, 0) = model.function_consistency(0, 2) = 0.8;
  model.function_consistency(2, 1) = model.function_consistency(1, 2) = 1.2;
  model.function_consistency(0, 1) = model.function_consistency(1, 0) = 1.0;
  // D_f of the patient's f0 and f1 to each style's shape of that function.
  const double d0[3] = {1.0, 4.0, 2.8}, d1[3] = {10.0, 4.0, 5.6};
  std::vector<GroupMember> members(2);
  for (std::size_t m = 0; m < 2; ++m) {
    members[m].classification.distances = Eigen::VectorXd::Constant(9, 50.0);
    members[m].classification.likelihoods.style = Eigen::VectorXd::Zero(3);
    members[m].classification.likelihoods.function = Eigen::VectorXd::Zero(3);
    for (int s = 0; s < 3; ++s) members[m].classification.distances(3 * s + static_cast<int>(m)) = (m == 0 ? d0 : d1)[s];
  }
  const std::vector<int> functions = {0, 1}, missing = {2};
  auto ranking = [&](ReplacementStrategy strategy) {
    auto r = replace_for_group(model, members, functions, missing, strategy);
    REQUIRE(r.ok());
    REQUIRE(r->size() == 1);
    CHECK((*r)[0].missing_function == 2);
    std::string order;
    for (const ReplacementCandidate& c : (*r)[0].candidates) {
      order += model.style_names[static_cast<std::size_t>(c.style)];
      CHECK(model.labels[static_cast<std::size_t>(c.library_index)] == ShapeLabel{c.style, 2});  // the donor is that style's f2
    }
    return order;
  };
  CHECK(ranking(ReplacementStrategy::kAverage) == "BCA");   // means 4, 4.2, 5.5
  CHECK(ranking(ReplacementStrategy::kWeighted) == "CAB");  // f0 weighted 0.69: 3.67, 3.79, 4
  CHECK(ranking(ReplacementStrategy::kBest) == "ACB");      // f0 alone: 1, 2.8, 4
  // A missing function that a member has, and one out of range, are errors.
  CHECK_FALSE(replace_for_group(model, members, functions, std::vector<int>{1}, ReplacementStrategy::kAverage).ok());
  CHECK_FALSE(replace_for_group(model, members, functions, std::vector<int>{7}, ReplacementStrategy::kAverage).ok());
  CHECK_FALSE(replace_for_group(model, members, std::vector<int>{0}, missing, ReplacementStrategy::kAverage).ok());
}
