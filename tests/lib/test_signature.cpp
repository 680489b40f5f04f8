// Compact signatures (signature.h) and a library's signature index (library_index.h): the
// embedding against D_f, the principal space against known planes, the lists against known
// clusters, the index's queries against the exact scan, and its upkeep by add and remove.
#include <algorithm>
#include <map>
#include <set>
#include <string>
#include <vector>

#include <doctest/doctest.h>

#include "support/synthetic_library.h"

#include "turnstyle/base/random.h"
#include "turnstyle/store/library_index.h"
#include "turnstyle/store/library_model.h"
#include "turnstyle/store/signature.h"
#include "turnstyle/synth/synthetic.h"

using namespace turnstyle;

namespace {

const FeatureOptions& kOptions = test::kSyntheticLibraryOptions;
using test::synthetic_library;
using test::SyntheticLibrary;
std::string sha_of(int i) { return test::synthetic_sha(i); }

}  // namespace

TEST_CASE("signature embedding: its L1 distance is D_f when the measurement error is zero") {
  const SyntheticLibrary lib = synthetic_library(4, 3);
  Model metric = lib.model.metric;
  metric.descriptor_error = Eigen::MatrixXd::Zero(kDescriptorCount, kOptions.descriptor_bins);
  const ShapeFeatures a = synth::synthetic_shape_features(1, 2, kOptions, 7, 1), b = synth::synthetic_shape_features(3, 0, kOptions, 7);
  auto ea = signature_embedding(metric, a), eb = signature_embedding(metric, b);
  REQUIRE(ea.ok());
  REQUIRE(eb.ok());
  CHECK(ea->size() == kDescriptorCount * kOptions.descriptor_bins);
  auto d = metric_distances(metric, a, b);
  REQUIRE(d.ok());
  const double d_f = d->dot(metric.weights.weight);
  CHECK((*ea - *eb).lpNorm<1>() == doctest::Approx(d_f).epsilon(1e-12));
  // Features without what the metric compares are refused, not embedded as zeros.
  ShapeFeatures bare = a;
  bare.descriptors.reset();
  CHECK(signature_embedding(metric, bare).status().code() == ErrorCode::kInvalidArgument);
  ShapeFeatures nan = a;
  nan.descriptors->first(3, 4) = std::numeric_limits<double>::quiet_NaN();
  CHECK_FALSE(signature_embedding(metric, nan).ok());
}

TEST_CASE("signature space: the principal directions of points on a plane keep their distances, both paths") {
  for (const Eigen::Index dims : {Eigen::Index{40}, Eigen::Index{700}}) {  // the covariance, and the randomized range finder
    CAPTURE(dims);
    Rng rng(3);
    Eigen::MatrixXd basis = Eigen::MatrixXd::NullaryExpr(2, dims, [&] { return rng.normal(); });
    const Eigen::VectorXd offset = Eigen::VectorXd::NullaryExpr(dims, [&] { return rng.uniform(-1, 1); });
    Eigen::MatrixXd points(300, dims);
    for (Eigen::Index i = 0; i < points.rows(); ++i) points.row(i) = offset.transpose() + rng.normal() * basis.row(0) + 3 * rng.normal() * basis.row(1);
    auto space = principal_space(points, {.dimensions = 8});
    REQUIRE_MESSAGE(space.ok(), space.status().to_string());
    CHECK(space->dimensions() == 8);
    // Rows orthonormal; the first two span the plane, so projected distances are the distances.
    const Eigen::MatrixXd projection = space->projection.cast<double>();
    CHECK((projection * projection.transpose() - Eigen::MatrixXd::Identity(8, 8)).cwiseAbs().maxCoeff() < 1e-6);
    for (int k = 0; k < 20; ++k) {
      const Eigen::VectorXd a = points.row(rng.below(300)).transpose(), b = points.row(rng.below(300)).transpose();
      const double projected = (projection * (a - b)).norm();
      CHECK(projected == doctest::Approx((a - b).norm()).epsilon(1e-6));
    }
    // Quantized: each coordinate within half a step.
    const Eigen::VectorXd p = points.row(17).transpose();
    const Eigen::VectorXd exact = projection * (p - space->mean);
    const Eigen::VectorXf decoded = decode_signature(*space, encode_signature(*space, p));
    for (int d = 0; d < 8; ++d) CHECK(std::abs(decoded(d) - exact(d)) <= 0.5 * space->step(d) + 1e-4);
  }
  CHECK(principal_space(Eigen::MatrixXd::Zero(1, 5), {}).status().code() == ErrorCode::kInvalidArgument);
}

TEST_CASE("signature lists: separated clusters get a list each, and nearest_lists is the brute-force nearest") {
  Rng rng(11);
  Eigen::MatrixXd points(400, 6);
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    const int cluster = static_cast<int>(i % 4);
    for (Eigen::Index d = 0; d < 6; ++d) points(i, d) = (d == cluster ? 50.0 : 0.0) + rng.normal();
  }
  auto space = principal_space(points, {.dimensions = 6});
  REQUIRE(space.ok());
  std::vector<SignatureCode> codes = encode_signatures(*space, points);
  REQUIRE(codes.size() == 400);
  CHECK(codes[5] == encode_signature(*space, points.row(5).transpose()));
  REQUIRE(fit_lists(*space, codes, 4, {}).ok());
  CHECK(space->lists() == 4);
  Eigen::MatrixXf decoded(400, 6);
  for (std::size_t i = 0; i < codes.size(); ++i) decoded.row(static_cast<Eigen::Index>(i)) = decode_signature(*space, codes[i]).transpose();
  const std::vector<std::int32_t> lists = nearest_lists(*space, decoded);
  std::map<int, std::set<std::int32_t>> lists_of_cluster;
  for (std::size_t i = 0; i < lists.size(); ++i) {
    lists_of_cluster[static_cast<int>(i % 4)].insert(lists[i]);
    Eigen::Index brute = 0;
    (space->centroids.rowwise() - decoded.row(static_cast<Eigen::Index>(i))).rowwise().squaredNorm().minCoeff(&brute);
    CHECK(lists[i] == brute);
  }
  std::set<std::int32_t> used;
  for (const auto& [cluster, l] : lists_of_cluster) {
    CHECK(l.size() == 1);
    used.insert(*l.begin());
  }
  CHECK(used.size() == 4);
  // Refusals: no codes, codes of another length.
  SignatureSpace copy = *space;
  CHECK(fit_lists(copy, {}, 4, {}).code() == ErrorCode::kInvalidArgument);
  const std::vector<SignatureCode> short_codes = {SignatureCode(5, 0), SignatureCode(5, 1)};
  CHECK(fit_lists(copy, short_codes, 2, {}).code() == ErrorCode::kInvalidArgument);
  CHECK(principal_space(points, {.dimensions = 0}).status().code() == ErrorCode::kInvalidArgument);
  CHECK(principal_space(points, {.dimensions = 5000}).status().code() == ErrorCode::kInvalidArgument);
  const std::vector<std::int32_t> probed = probe_lists(*space, decoded.row(0).transpose(), 2);
  REQUIRE(probed.size() == 2);
  CHECK(probed[0] == lists[0]);
}

TEST_CASE("signature space: serialized and read back, damaged bytes refused") {
  const SyntheticLibrary lib = synthetic_library(6, 4);
  auto built = build_library_index(const_cast<MemoryLibrary&>(lib.store), lib.model);
  REQUIRE(built.ok());
  auto index = load_library_index(lib.store, lib.model);
  REQUIRE(index.ok());
  REQUIRE(index->has_value());
  const std::vector<std::uint8_t> bytes = serialize((*index)->space);
  auto back = deserialize_signature_space(bytes);
  REQUIRE_MESSAGE(back.ok(), back.status().to_string());
  CHECK(back->projection == (*index)->space.projection);
  CHECK(back->centroids == (*index)->space.centroids);
  CHECK(back->metric_crc == (*index)->space.metric_crc);
  CHECK(serialize(*back) == bytes);
  for (std::size_t i = 0; i < bytes.size(); i += 97) {
    std::vector<std::uint8_t> bad = bytes;
    bad[i] ^= 0x10;
    CHECK_FALSE(deserialize_signature_space(bad).ok());
  }
  for (std::size_t n = 0; n < bytes.size(); n += 211) CHECK_FALSE(deserialize_signature_space(std::span(bytes.data(), n)).ok());
}

TEST_CASE("library index: queries through it against the exact scan, and its upkeep by add, remove and learning again") {
  SyntheticLibrary lib = synthetic_library(40, 8);  // 320 shapes: 18 lists
  // Before an index is built, queries compare every shape and say why.
  const ShapeFeatures query = synth::synthetic_shape_features(12, 5, kOptions, 7, 1);  // a second scan of (s12, f5)
  auto before = classify_in_library(lib.store, lib.model, query);
  REQUIRE(before.ok());
  CHECK_FALSE(before->search.indexed);
  CHECK(before->search.note.find("no index") != std::string::npos);
  CHECK(before->ids.size() == 320);
  auto built = build_library_index(lib.store, lib.model);
  REQUIRE_MESSAGE(built.ok(), built.status().to_string());
  CHECK(built->entries == 320);
  CHECK(built->lists == 18);
  // Every list read and every shape a candidate: the exact answer, bit for bit.
  auto all = classify_in_library(lib.store, lib.model, query, {.candidates = 1000, .probes = 1000});
  auto exact = classify_in_library(lib.store, lib.model, query, {.exact = true});
  REQUIRE(all.ok());
  REQUIRE(exact.ok());
  CHECK(all->search.indexed);
  CHECK(all->search.entries == 320);
  CHECK(exact->search.note == "exact scan asked for");
  CHECK(all->ids == exact->ids);
  CHECK(all->classification.distances == exact->classification.distances);
  CHECK(all->classification.style == exact->classification.style);
  CHECK(all->classification.function == exact->classification.function);
  // 128 candidates among 16 lists: the exact top 10 among the candidates.
  int found = 0, asked = 0;
  for (int q = 0; q < 8; ++q) {
    const ShapeFeatures f = synth::synthetic_shape_features(q * 5, q, kOptions, 7, 1);
    auto x = classify_in_library(lib.store, lib.model, f, {.exact = true});
    auto i = classify_in_library(lib.store, lib.model, f, {.candidates = 128});
    REQUIRE(x.ok());
    REQUIRE(i.ok());
    CHECK(i->search.indexed);
    CHECK(i->search.candidates == 128);
    CHECK(i->nearest_id == x->nearest_id);
    std::vector<std::pair<double, std::int64_t>> ranked;
    for (std::size_t k = 0; k < x->ids.size(); ++k) ranked.emplace_back(x->classification.distances(static_cast<Eigen::Index>(k)), x->ids[k]);
    std::partial_sort(ranked.begin(), ranked.begin() + 10, ranked.end());
    for (int k = 0; k < 10; ++k) found += std::count(i->ids.begin(), i->ids.end(), ranked[static_cast<std::size_t>(k)].second) > 0, ++asked;
  }
  CHECK(found >= asked * 9 / 10);
  // The prefilter reads the same lists and keeps only those functions.
  const std::vector<std::string> f5 = {"f5"};
  auto filtered = classify_in_library(lib.store, lib.model, query, {}, f5);
  REQUIRE(filtered.ok());
  CHECK(filtered->search.indexed);
  CHECK(filtered->function_names == f5);
  CHECK(filtered->style_names[static_cast<std::size_t>(filtered->classification.style)] == "s12");
  // Replacement through the index: the exact ranking of the candidate styles (here the same top).
  std::vector<ShapeFeatures> patient;
  std::vector<std::string> functions;
  for (int f = 1; f < 5; ++f) {
    patient.push_back(synth::synthetic_shape_features(41, f, kOptions, 7));
    functions.push_back("f" + std::to_string(f));
  }
  LibrarySearch searched;
  auto indexed_replace = replace_from_library(lib.store, lib.model, patient, functions, "f0", ReplacementStrategy::kWeighted, 5, {}, &searched);
  auto exact_replace = replace_from_library(lib.store, lib.model, patient, functions, "f0", ReplacementStrategy::kWeighted, 5, {.exact = true});
  REQUIRE(indexed_replace.ok());
  REQUIRE(exact_replace.ok());
  CHECK(searched.indexed);
  CHECK(searched.candidates < 40 * 5);  // fewer shapes than every style's
  REQUIRE_FALSE(indexed_replace->empty());
  CHECK(indexed_replace->front().style == exact_replace->front().style);
  CHECK(indexed_replace->front().score == exact_replace->front().score);
  // A shape added after learning is indexed in its transaction and found by its second scan.
  LibraryIndexer indexer(lib.store);
  LibraryShape added{0, "syn/new", sha_of(5000), "s77", "f2", kOptions, synth::synthetic_shape_features(77, 2, kOptions, 7)};
  REQUIRE(indexer.annotate(added).ok());
  REQUIRE(added.index_entries.size() == 1);
  auto id = lib.store.add(added);
  REQUIRE(id.ok());
  auto again = classify_in_library(lib.store, lib.model, synth::synthetic_shape_features(77, 2, kOptions, 7, 1));
  REQUIRE(again.ok());
  CHECK(again->nearest_id == *id);
  LibraryShape unlabelled = added;
  unlabelled.style = "";
  REQUIRE(indexer.annotate(unlabelled).ok());
  CHECK(unlabelled.index_entries.empty());
  auto reports = describe_library_indexes(lib.store, std::vector<std::string>{feature_options_key(kOptions)});
  REQUIRE(reports.ok());
  REQUIRE(reports->size() == 1);
  CHECK((*reports)[0].entries == 321);
  CHECK_FALSE((*reports)[0].stale);
  // Removed: gone from the index too.
  CHECK(*lib.store.remove_source("syn/new") == 1);
  auto removed = classify_in_library(lib.store, lib.model, synth::synthetic_shape_features(77, 2, kOptions, 7, 1));
  REQUIRE(removed.ok());
  CHECK(removed->nearest_id != *id);
  // Learned again (other weights): the index is stale, queries say so and compare every shape.
  LibraryLearningOptions lo;
  lo.model.metrics = MetricSet::kDescriptors;
  lo.max_pairs = 2000;  // a sample: other weights
  auto relearned = learn_library_model(lib.store, kOptions, lo);
  REQUIRE(relearned.ok());
  REQUIRE(save_library_model(lib.store, *relearned).ok());
  auto stale = classify_in_library(lib.store, *relearned, query);
  REQUIRE(stale.ok());
  CHECK_FALSE(stale->search.indexed);
  CHECK(stale->search.note.find("earlier model") != std::string::npos);
  CHECK(stale->ids.size() == 320);
  CHECK((*describe_library_indexes(lib.store, std::vector<std::string>{feature_options_key(kOptions)}))[0].stale);
  LibraryIndexer after(lib.store);  // a stale index takes no new entries
  REQUIRE(after.annotate(added).ok());
  CHECK(added.index_entries.empty());
  // An index blob that cannot be read: the queries refuse it (a damaged library), an add goes on without it.
  REQUIRE(build_library_index(lib.store, *relearned).ok());
  const std::string name = library_index_name(MetricSet::kDescriptors, kOptions);
  std::vector<std::uint8_t> damaged = **lib.store.get_blob(name);
  damaged[damaged.size() / 2] ^= 0x55;
  REQUIRE(lib.store.put_blob(name, damaged).ok());
  CHECK_FALSE(classify_in_library(lib.store, *relearned, query).ok());
  CHECK(classify_in_library(lib.store, *relearned, query, {.exact = true}).ok());
  LibraryIndexer damaged_indexer(lib.store);
  REQUIRE(damaged_indexer.annotate(added).ok());
  CHECK(added.index_entries.empty());
}
