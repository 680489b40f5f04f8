// A library's shapes near a group of scans (library_neighbourhood.h): with every style taken it
// is the library held whole and decides as it does; with a few styles it holds the scans' own
// style whole and decides as the whole library; its bounds; LibrarySource across threads.
#include <algorithm>
#include <memory>
#include <string>
#include <vector>

#include <doctest/doctest.h>

#include "support/synthetic_library.h"

#include "turnstyle/base/parallel.h"
#include "turnstyle/decide/group.h"
#include "turnstyle/store/library_index.h"
#include "turnstyle/store/library_neighbourhood.h"

using namespace turnstyle;

namespace {

const FeatureOptions& kOptions = test::kSyntheticLibraryOptions;

/// Second scans (variant 1) of style `style`'s shapes of functions [0, functions), skipping
/// `missing`: one patient's or set's group.
std::vector<ShapeFeatures> group_scans(int style, int functions, int missing = -1) {
  std::vector<ShapeFeatures> out;
  for (int f = 0; f < functions; ++f) {
    if (f != missing) out.push_back(synth::synthetic_shape_features(style, f, kOptions, 7, 1));
  }
  return out;
}

/// The scans as group members classified against `model`.
std::vector<GroupMember> members_of(const Model& model, const std::vector<ShapeFeatures>& scans) {
  std::vector<GroupMember> out;
  for (const ShapeFeatures& f : scans) {
    auto c = classify(model, f);
    REQUIRE_MESSAGE(c.ok(), c.status().to_string());
    out.push_back({f, std::move(*c), {}});
  }
  return out;
}

/// Each member's (style, function) names under a single-step sort as the style `style`.
std::vector<std::string> sorted_labels(const Model& model, const std::vector<ShapeFeatures>& scans, const std::string& style,
                                       std::vector<int> unavailable = {}) {
  const std::vector<GroupMember> members = members_of(model, scans);
  GroupSortOptions o;
  o.style = style;
  o.unavailable_functions = std::move(unavailable);
  auto sorted = sort_group(model, members, o);
  REQUIRE_MESSAGE(sorted.ok(), sorted.status().to_string());
  std::vector<std::string> out;
  for (const ShapeLabel& l : sorted->labels) {
    out.push_back(sorted->style_names[static_cast<std::size_t>(l.style)] + "/" + model.function_names[static_cast<std::size_t>(l.function)]);
  }
  return out;
}

}  // namespace

TEST_CASE("library neighbourhood: with every style taken it is the library held whole, and classifies, sorts and replaces as it does") {
  test::SyntheticLibrary lib = test::synthetic_library(12, 6);
  REQUIRE(build_library_index(lib.store, lib.model).ok());
  auto index = load_library_index(lib.store, lib.model);
  REQUIRE(index.ok());
  REQUIRE(index->has_value());
  auto held = library_as_model(lib.store, lib.model, 1u << 20, 2);
  REQUIRE(held.ok());
  const std::vector<ShapeFeatures> scans = group_scans(3, 6, 2);  // style s3 without f2
  auto near = library_neighbourhood(lib.store, lib.model, *index, scans, {.styles = 100});
  REQUIRE_MESSAGE(near.ok(), near.status().to_string());
  CHECK(near->search.indexed);
  CHECK(near->search.candidates == 72);
  CHECK(near->styles.size() == 12);
  const Model& m = near->model;
  CHECK(m.paths == held->paths);
  CHECK(m.labels == held->labels);
  CHECK(m.style_names == held->style_names);
  CHECK(m.function_names == held->function_names);
  CHECK(m.combined.size() == 0);  // a query model: no D_f between its shapes
  for (const ShapeFeatures& f : scans) {
    auto a = classify(m, f), b = classify(*held, f);
    REQUIRE(a.ok());
    REQUIRE(b.ok());
    CHECK(a->distances == b->distances);
    CHECK(a->style == b->style);
    CHECK(a->function == b->function);
  }
  // A new patient's sort, then its donors for the missing f2: the held model's, one by one.
  CHECK(sorted_labels(m, scans, "patient", {2}) == sorted_labels(*held, scans, "patient", {2}));
  const std::vector<GroupMember> near_members = members_of(m, scans), held_members = members_of(*held, scans);
  const std::vector<int> functions = {0, 1, 3, 4, 5};
  const std::vector<int> missing = {2};
  auto near_donors = replace_for_group(m, near_members, functions, missing, ReplacementStrategy::kWeighted);
  auto held_donors = replace_for_group(*held, held_members, functions, missing, ReplacementStrategy::kWeighted);
  REQUIRE_MESSAGE(near_donors.ok(), near_donors.status().to_string());
  REQUIRE(held_donors.ok());
  const auto& a = near_donors->front().candidates;
  const auto& b = held_donors->front().candidates;
  REQUIRE(a.size() == b.size());
  CHECK(a.front().style == 3);  // the patient's own style supplies its f2 first
  for (std::size_t i = 0; i < a.size(); ++i) {
    CHECK(a[i].style == b[i].style);
    CHECK(a[i].library_index == b[i].library_index);
    CHECK(a[i].score == doctest::Approx(b[i].score).epsilon(1e-9));  // the learned consistency against the held shapes' own
  }
  // With pairs: D_f between the shapes, what multi-step sorting reads (a query model refuses it).
  auto pairwise = library_neighbourhood(lib.store, lib.model, *index, scans, {.styles = 100, .max_pairs = 72 * 71 / 2});
  REQUIRE(pairwise.ok());
  CHECK(pairwise->model.combined == held->combined);
  GroupSortOptions multistep;
  multistep.style = "patient";
  multistep.sort.multistep = true;
  CHECK(sort_group(m, near_members, multistep).status().code() == ErrorCode::kInvalidArgument);
  CHECK(sort_group(pairwise->model, members_of(pairwise->model, scans), multistep).ok());
}

TEST_CASE("library neighbourhood: a few styles near a new patient's scans sort and replace as the whole library does, within its bounds") {
  test::SyntheticLibrary lib = test::synthetic_library(40, 8);  // 320 shapes
  REQUIRE(build_library_index(lib.store, lib.model).ok());
  auto index = load_library_index(lib.store, lib.model);
  REQUIRE(index.ok());
  auto held = library_as_model(lib.store, lib.model, 1u << 20, 2);
  REQUIRE(held.ok());
  const std::vector<int> functions = {0, 1, 2, 4, 5, 6, 7};
  const std::vector<int> missing = {3};
  for (const int style : {50, 51, 52}) {  // styles the library does not hold
    const std::vector<ShapeFeatures> scans = group_scans(style, 8, 3);
    auto near = library_neighbourhood(lib.store, lib.model, *index, scans, {.styles = 8});
    REQUIRE_MESSAGE(near.ok(), near.status().to_string());
    CHECK(near->search.indexed);
    CHECK(near->styles.size() == 8);
    CHECK(near->model.size() == 8 * 8);  // whole styles
    CHECK(near->search.candidates == near->model.size());
    // Every scan gets its own function, as against the whole library.
    const std::vector<std::string> whole = sorted_labels(*held, scans, "patient", missing);
    CHECK(sorted_labels(near->model, scans, "patient", missing) == whole);
    for (std::size_t i = 0; i < functions.size(); ++i) CHECK(whole[i] == "patient/f" + std::to_string(functions[i]));
    // The first donor of f3 is the whole library's.
    auto near_donors = replace_for_group(near->model, members_of(near->model, scans), functions, missing, ReplacementStrategy::kWeighted);
    auto held_donors = replace_for_group(*held, members_of(*held, scans), functions, missing, ReplacementStrategy::kWeighted);
    REQUIRE(near_donors.ok());
    REQUIRE(held_donors.ok());
    const ReplacementCandidate& a = near_donors->front().candidates.front();
    const ReplacementCandidate& b = held_donors->front().candidates.front();
    CHECK(near->model.paths[static_cast<std::size_t>(a.library_index)] == held->paths[static_cast<std::size_t>(b.library_index)]);
    CHECK(a.score == doctest::Approx(b.score).epsilon(1e-9));
  }
  const std::vector<ShapeFeatures> scans = group_scans(12, 8);
  // Without the index, or asked to be exact: every labelled shape, and the note says why.
  auto exact = library_neighbourhood(lib.store, lib.model, *index, scans, {.query = {.exact = true}});
  REQUIRE(exact.ok());
  CHECK_FALSE(exact->search.indexed);
  CHECK(exact->search.note == "exact scan asked for");
  CHECK(exact->model.size() == 320);
  auto unindexed = library_neighbourhood(lib.store, lib.model, std::nullopt, scans);
  REQUIRE(unindexed.ok());
  CHECK(unindexed->search.note.find("no index") != std::string::npos);
  // Bounds: shapes and pairs; no scan.
  CHECK(library_neighbourhood(lib.store, lib.model, *index, scans, {.styles = 4, .max_shapes = 10}).status().code() == ErrorCode::kLimitExceeded);
  CHECK(library_neighbourhood(lib.store, lib.model, *index, scans, {.styles = 4, .max_pairs = 10}).status().code() == ErrorCode::kLimitExceeded);
  CHECK(library_neighbourhood(lib.store, lib.model, *index, {}, {}).status().code() == ErrorCode::kInvalidArgument);
}

TEST_CASE("library source: each call gives its scans' neighbourhood, the same from concurrent callers, and a library without an index is held whole") {
  auto lib = std::make_shared<test::SyntheticLibrary>();
  test::fill_synthetic_library(*lib, 40, 8);
  const std::shared_ptr<const LibraryStore> store(lib, &lib->store);
  // Before an index is built: held whole, within the pair bound.
  auto held = library_model_source(store, lib->model, 1u << 20, {}, 2);
  REQUIRE(held.ok());
  CHECK(dynamic_cast<const HeldModel*>(held->get()) != nullptr);
  CHECK(library_model_source(store, lib->model, 100).status().code() == ErrorCode::kLimitExceeded);
  REQUIRE(build_library_index(lib->store, lib->model).ok());
  auto source = library_model_source(store, lib->model, 1000, {.styles = 3});
  REQUIRE(source.ok());
  const auto* near = dynamic_cast<const LibrarySource*>(source->get());
  REQUIRE(near != nullptr);
  CHECK(near->indexed());
  CHECK((*source)->metric().function_names == lib->model.metric.function_names);
  // One scan: the styles of its nearest shapes, whole.
  auto whole = library_as_model(*store, lib->model, 1u << 20, 2);
  REQUIRE(whole.ok());
  std::vector<std::shared_ptr<const Model>> models(8);
  const std::vector<ShapeFeatures> scans = group_scans(20, 8);
  REQUIRE(parallel_for(models.size(), 2, [&](std::size_t i) -> Status {
            TS_ASSIGN_OR_RETURN(models[i], (*source)->model_for(std::span<const ShapeFeatures>(&scans[i], 1), ModelUse::kGroup));
            return Status();
          }).ok());
  for (std::size_t i = 0; i < models.size(); ++i) {
    // The whole library's nearest shape is among them: the scan's nearest is the same.
    auto here = classify(*models[i], scans[i]), there = classify(*whole, scans[i]);
    REQUIRE(here.ok());
    REQUIRE(there.ok());
    CHECK(models[i]->paths[static_cast<std::size_t>(here->nearest)] == whole->paths[static_cast<std::size_t>(there->nearest)]);
    CHECK(here->distances.minCoeff() == there->distances.minCoeff());
    CHECK(models[i]->size() <= 3 * 8);
    auto again = (*source)->model_for(std::span<const ShapeFeatures>(&scans[i], 1), ModelUse::kGroup);
    REQUIRE(again.ok());
    CHECK((*again)->paths == models[i]->paths);
  }
  // Pairwise for multi-step sorting, within the source's bound (3 styles × 8 = 24 shapes: 276 pairs).
  auto pairwise = (*source)->model_for(scans, ModelUse::kPairwise);
  REQUIRE(pairwise.ok());
  CHECK((*pairwise)->combined.rows() == static_cast<Eigen::Index>((*pairwise)->size()));
  // A tighter bound keeps the nearest styles that fit (2 styles are 120 pairs, 1 is 28), and
  // refuses when not even the nearest fits; a query model is not bounded by pairs.
  auto tight = library_model_source(store, lib->model, 100, {.styles = 3});
  REQUIRE(tight.ok());
  auto one_style = (*tight)->model_for(scans, ModelUse::kPairwise);
  REQUIRE(one_style.ok());
  CHECK((*one_style)->size() == 8);
  const auto& three = (*pairwise)->style_names;
  CHECK(std::count(three.begin(), three.end(), (*one_style)->style_names.front()) == 1);
  auto tightest = library_model_source(store, lib->model, 20, {.styles = 3});
  REQUIRE(tightest.ok());
  CHECK((*tightest)->model_for(scans, ModelUse::kPairwise).status().code() == ErrorCode::kLimitExceeded);
  CHECK((*tightest)->model_for(scans, ModelUse::kGroup).ok());
}

TEST_CASE("library source: a scan classified on its own compares the shapes classify_in_library does, and gets its labels") {
  auto lib = std::make_shared<test::SyntheticLibrary>();
  test::fill_synthetic_library(*lib, 40, 8);
  const std::shared_ptr<const LibraryStore> store(lib, &lib->store);
  REQUIRE(build_library_index(lib->store, lib->model).ok());
  // 40 candidates of 320 shapes: fewer than the 3 whole styles a group would get (24) would not
  // tell the two apart, more than one style's 8 would.
  const LibraryQueryOptions query{.candidates = 40};
  auto source = library_model_source(store, lib->model, 1000, {.query = query, .styles = 3});
  REQUIRE(source.ok());
  for (const ShapeFeatures& scan : group_scans(20, 8)) {
    auto model = (*source)->model_for(std::span<const ShapeFeatures>(&scan, 1), ModelUse::kClassify);
    REQUIRE(model.ok());
    CHECK((*model)->size() == 40);
    auto here = classify(**model, scan);
    auto there = classify_in_library(lib->store, lib->model, scan, query);
    REQUIRE(here.ok());
    REQUIRE(there.ok());
    REQUIRE(there->search.indexed);
    CHECK((*model)->function_names[static_cast<std::size_t>(here->function)] ==
          there->function_names[static_cast<std::size_t>(there->classification.function)]);
    CHECK((*model)->style_names[static_cast<std::size_t>(here->style)] ==
          there->style_names[static_cast<std::size_t>(there->classification.style)]);
    std::vector<double> a(here->distances.begin(), here->distances.end());
    std::vector<double> b(there->classification.distances.begin(), there->classification.distances.end());
    std::sort(a.begin(), a.end());
    std::sort(b.begin(), b.end());
    // The same D_f to the same shapes, to rounding: the two sum the weighted metrics in different orders.
    REQUIRE(a.size() == b.size());
    for (std::size_t i = 0; i < a.size(); ++i) CHECK(a[i] == doctest::Approx(b[i]).epsilon(1e-12));
    // A group's model for the same scan takes whole styles instead: a different set of shapes.
    auto group = (*source)->model_for(std::span<const ShapeFeatures>(&scan, 1), ModelUse::kGroup);
    REQUIRE(group.ok());
    CHECK((*group)->size() == 3 * 8);
  }
}
