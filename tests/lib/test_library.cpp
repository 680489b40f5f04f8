// Feature blobs (feature_blob.h), the in-memory library store (library.h), and learning from
// and querying a library (library_model.h) against the model file's answers.
#include <algorithm>
#include <map>
#include <string>
#include <vector>

#include <doctest/doctest.h>

#include "support/library_contract.h"
#include "support/resealed.h"
#include "turnstyle/decide/model.h"
#include "turnstyle/shape/feature_blob.h"
#include "turnstyle/store/library_model.h"
#include "turnstyle/synth/synthetic.h"

using namespace turnstyle;

TEST_CASE("feature blob: round trip, the options it carries, and refusals of damaged blobs") {
  FeatureOptions o;
  o.spectral = true;
  o.outline_samples = 64;
  o.descriptor_bins = 16;
  o.shape_dna_count = 12;
  o.seed = 99;
  const ShapeFeatures f = test::synthetic_features(4, o);
  const std::vector<std::uint8_t> blob = serialize_features(f, o);
  auto back = deserialize_features(blob);
  REQUIRE_MESSAGE(back.ok(), back.status().to_string());
  CHECK(back->options == o);
  CHECK(*back->features.outline == *f.outline);
  CHECK(back->features.descriptors->first == f.descriptors->first);
  CHECK(back->features.descriptors->bins == 16);
  CHECK(*back->features.shape_dna == *f.shape_dna);
  CHECK(*back->features.adf_signature == *f.adf_signature);
  CHECK(back->features.symmetry_score == f.symmetry_score);
  // Without the optional parts.
  ShapeFeatures bare;
  bare.outline = f.outline;
  auto bare_back = deserialize_features(serialize_features(bare, o));
  REQUIRE(bare_back.ok());
  CHECK_FALSE(bare_back->features.descriptors.has_value());
  CHECK_FALSE(bare_back->features.shape_dna.has_value());
  // Every flipped byte is caught (magic, version or CRC), every truncation refused.
  for (std::size_t i = 0; i < blob.size(); i += 7) {
    std::vector<std::uint8_t> bad = blob;
    bad[i] ^= 0x40;
    CHECK_FALSE(deserialize_features(bad).ok());
  }
  for (std::size_t n = 0; n < blob.size(); n += 13) {
    CHECK_FALSE(deserialize_features(std::span(blob.data(), n)).ok());
  }
  std::vector<std::uint8_t> other_version = blob;
  other_version[4] = kFeatureBlobVersion + 1;
  CHECK(deserialize_features(other_version).status().code() == ErrorCode::kUnsupported);
  // A version 1 blob (descriptors sampled before DescriptorSet version 2) is read only
  // without descriptors; with them it is refused, saying to compute the features again.
  const Status old_descriptors = deserialize_features(test::with_version(blob, 1)).status();
  CHECK(old_descriptors.code() == ErrorCode::kUnsupported);
  CHECK(old_descriptors.message().find("compute its features again") != std::string::npos);
  FeatureOptions outline_only = o;
  outline_only.descriptors = false;
  outline_only.spectral = false;
  auto old_outline = deserialize_features(test::with_version(serialize_features(bare, outline_only), 1));
  REQUIRE_MESSAGE(old_outline.ok(), old_outline.status().message());
  CHECK(*old_outline->features.outline == *f.outline);
  // A version 2 blob's spectral block is ShapeDNA alone: with spectral options it is refused,
  // without them (3D descriptors of the current sampling) read.
  const Status old_spectral = deserialize_features(test::with_version(blob, 2)).status();
  CHECK(old_spectral.code() == ErrorCode::kUnsupported);
  CHECK(old_spectral.message().find("feature blob: version 2 holds spectral features without the ADF signature") != std::string::npos);
  FeatureOptions no_spectral = o;
  no_spectral.spectral = false;
  ShapeFeatures without_spectral = f;
  without_spectral.shape_dna.reset();
  without_spectral.adf_signature.reset();
  auto version_2 = deserialize_features(test::with_version(serialize_features(without_spectral, no_spectral), 2));
  REQUIRE_MESSAGE(version_2.ok(), version_2.status().message());
  CHECK(version_2->features.descriptors->first == f.descriptors->first);
  // An ADF signature of another length is a parse error.
  ShapeFeatures short_adf = f;
  short_adf.adf_signature = Eigen::VectorXd::Zero(kAdfSignatureSize - 1);
  CHECK(deserialize_features(serialize_features(short_adf, o)).status().code() == ErrorCode::kParseError);
  std::vector<std::uint8_t> crc = blob;
  crc[blob.size() / 2] ^= 1;
  CHECK(deserialize_features(crc).status().code() == ErrorCode::kCorrupted);
  CHECK(deserialize_features(blob, Limits{.max_input_bytes = 100}).status().code() == ErrorCode::kLimitExceeded);
}

TEST_CASE("feature options key: equal exactly when the features are interchangeable") {
  FeatureOptions a, b;
  b.threads = 7;  // how, not what
  CHECK(feature_options_key(a) == feature_options_key(b));
  for (int k = 0; k < 9; ++k) {
    FeatureOptions c = a;
    switch (k) {
      case 0: c.outline = false; break;
      case 1: c.descriptors = false; break;
      case 2: c.spectral = true; break;
      case 3: c.outline_samples = 64; break;
      case 4: c.ctiw_resolution = 3; break;
      case 5: c.shape_dna_count = 10; break;
      case 6: c.descriptor_base_points = 500; break;
      case 7: c.descriptor_bins = 16; break;
      default: c.seed = 12; break;
    }
    CAPTURE(k);
    CHECK(feature_options_key(c) != feature_options_key(a));
  }
}

TEST_CASE("memory library: the store contract") {
  MemoryLibrary store;
  test::check_library_contract(store);
}

TEST_CASE("memory library: a model trained from the library equals one trained from the same shapes") {
  FeatureOptions o;
  o.descriptors = false;
  o.outline_samples = 64;
  MemoryLibrary store;
  std::vector<TrainingShape> direct;
  const char* styles[] = {"a", "b", "c"};
  const char* functions[] = {"pawn", "rook", "king"};
  int n = 0;
  for (const char* s : styles) {
    for (const char* f : functions) {
      ShapeFeatures features = test::synthetic_features(static_cast<std::uint64_t>(n), o);
      features.descriptors.reset();
      features.shape_dna.reset();
      direct.push_back({std::string(s) + "_" + f, s, f, features});
      REQUIRE(store.add({0, direct.back().path, test::fake_sha256(n++), s, f, o, features}).ok());
    }
  }
  auto from_library = training_shapes(store, o);
  REQUIRE(from_library.ok());
  auto a = train_model(direct, o, {.metrics = MetricSet::kOutline, .threads = 1});
  auto b = train_model(std::move(*from_library), o, {.metrics = MetricSet::kOutline, .threads = 1});
  REQUIRE(a.ok());
  REQUIRE(b.ok());
  CHECK(serialize(*a) == serialize(*b));  // byte for byte: same shapes, order, labels, D_f, weights
}

namespace {

/// A library of `styles` × `functions` synthetic labelled shapes (synthetic_shape_features),
/// added to `store` and returned as training shapes in the same order.
std::vector<TrainingShape> fill_library(MemoryLibrary& store, int styles, int functions, const FeatureOptions& o) {
  std::vector<TrainingShape> shapes;
  for (int s = 0; s < styles; ++s) {
    for (int f = 0; f < functions; ++f) {
      const std::string style = "s" + std::to_string(s), function = "f" + std::to_string(f);
      shapes.push_back({style + "_" + function, style, function, synth::synthetic_shape_features(s, f, o, 3)});
      REQUIRE(store.add({0, shapes.back().path, test::fake_sha256(static_cast<int>(shapes.size())), style, function, o, shapes.back().features}).ok());
    }
  }
  return shapes;
}

}  // namespace

TEST_CASE("library model: learned from every pair it has train_model's weights, and its queries give the model file's labels and candidates") {
  FeatureOptions o;
  o.outline_samples = 32;
  o.descriptor_bins = 8;
  MemoryLibrary store;
  std::vector<TrainingShape> shapes = fill_library(store, 6, 5, o);
  auto model = train_model(shapes, o, {.metrics = MetricSet::kAll, .threads = 2});
  REQUIRE(model.ok());
  auto learned = learn_library_model(store, o, {.model = {.metrics = MetricSet::kAll, .threads = 2}});
  REQUIRE_MESSAGE(learned.ok(), learned.status().to_string());
  CHECK_FALSE(learned->learning.sampled);
  CHECK(learned->learning.pairs == 435);
  CHECK(learned->learning.sample_styles == 6);
  CHECK(learned->metric.weights.weight == model->weights.weight);
  CHECK(learned->metric.descriptor_error == model->descriptor_error);
  CHECK(learned->metric.size() == 0);  // no shapes, no D_f: the store has them
  // The kept model reads back equal.
  REQUIRE(save_library_model(store, *learned).ok());
  auto loaded = load_library_model(store, MetricSet::kAll, o);
  REQUIRE_MESSAGE(loaded.ok(), loaded.status().to_string());
  CHECK(loaded->metric.weights.weight == learned->metric.weights.weight);
  CHECK(loaded->metric.metric_names == model->metric_names);
  CHECK(load_library_model(store, MetricSet::kOutline, o).status().code() == ErrorCode::kNotFound);
  // Learning needs two labelled shapes of the options.
  MemoryLibrary one;
  REQUIRE(one.add({0, "only.glb", test::fake_sha256(1), "s0", "f0", o, shapes.front().features}).ok());
  REQUIRE(one.add({0, "unlabelled.glb", test::fake_sha256(2), "", "", o, shapes.back().features}).ok());
  const auto too_few = learn_library_model(one, o);
  CHECK(too_few.status().code() == ErrorCode::kInvalidArgument);
  CHECK(too_few.status().message().find("1 found") != std::string::npos);
  // Classification of shapes of a style the library lacks.
  const ShapeFeatures query_of_new_style = synth::synthetic_shape_features(9, 0, o, 3);
  for (int f = 0; f < 5; ++f) {
    const ShapeFeatures query = synth::synthetic_shape_features(9, f, o, 3);
    auto a = classify(*model, query);
    auto b = classify_in_library(store, *loaded, query, {.batch = 7, .threads = 2});
    REQUIRE(a.ok());
    REQUIRE_MESSAGE(b.ok(), b.status().to_string());
    CHECK(b->style_names == model->style_names);
    CHECK(b->function_names == model->function_names);
    CHECK(b->classification.style == a->style);
    CHECK(b->classification.function == a->function);
    CHECK(b->classification.nearest == a->nearest);
    CHECK(b->nearest_source == model->paths[static_cast<std::size_t>(a->nearest)]);
    CHECK((b->classification.likelihoods.function - a->likelihoods.function).cwiseAbs().maxCoeff() < 1e-12);
    CHECK((b->classification.likelihoods.style - a->likelihoods.style).cwiseAbs().maxCoeff() < 1e-12);
  }
  // The function prefilter: another scan of a stored shape, its function known.
  const std::vector<std::string> known = {"f2"};
  auto rescan = classify_in_library(store, *loaded, synth::synthetic_shape_features(3, 2, o, 3, 1), {}, known);
  REQUIRE_MESSAGE(rescan.ok(), rescan.status().to_string());
  CHECK(rescan->function_names == known);
  CHECK(rescan->style_names.size() == 6);
  CHECK(rescan->style_names[static_cast<std::size_t>(rescan->classification.style)] == "s3");
  CHECK(rescan->nearest_source == "s3_f2");
  CHECK(rescan->classification.distances.size() == 6);  // one function's shapes were read
  const std::vector<std::string> absent = {"f9"};
  CHECK(classify_in_library(store, *loaded, query_of_new_style, {}, absent).status().code() == ErrorCode::kInvalidArgument);
  // Replacement of f0 for a patient of that style with f1..f3, under every strategy.
  std::vector<ShapeFeatures> patient;
  std::vector<std::string> functions = {"f1", "f2", "f3"};
  std::vector<int> function_ids = {1, 2, 3};
  Eigen::MatrixXd to_library(3, static_cast<Eigen::Index>(model->size()));
  for (int f = 1; f <= 3; ++f) {
    patient.push_back(synth::synthetic_shape_features(9, f, o, 3));
    to_library.row(f - 1) = combined_distances(*model, patient.back())->transpose();
  }
  for (ReplacementStrategy strategy : {ReplacementStrategy::kAverage, ReplacementStrategy::kWeighted, ReplacementStrategy::kBest}) {
    auto expected = rank_replacements(to_library, function_ids, model->labels, model->function_consistency, 0, strategy);
    auto got = replace_from_library(store, *loaded, patient, functions, "f0", strategy, 4, {.batch = 5, .threads = 2});
    REQUIRE(expected.ok());
    REQUIRE_MESSAGE(got.ok(), got.status().to_string());
    REQUIRE(got->size() == 4);
    for (std::size_t i = 0; i < got->size(); ++i) {
      CHECK((*got)[i].style == model->style_names[static_cast<std::size_t>((*expected)[i].style)]);
      CHECK((*got)[i].source == model->paths[static_cast<std::size_t>((*expected)[i].library_index)]);
      CHECK((*got)[i].score == doctest::Approx((*expected)[i].score).epsilon(1e-12));
    }
  }
  // Refusals: a function the library never learned, a patient shape without its function.
  CHECK(replace_from_library(store, *loaded, patient, functions, "f7", ReplacementStrategy::kAverage, 4).status().code() == ErrorCode::kNotFound);
  std::vector<std::string> unlabelled = {"f1", "", "f3"};
  CHECK(replace_from_library(store, *loaded, patient, unlabelled, "f0", ReplacementStrategy::kAverage, 4).status().code() ==
        ErrorCode::kInvalidArgument);
}

TEST_CASE("library model: a sample keeps whole styles within the bound, reaches every function, and its weights stay near every pair's") {
  // Styles 0..11 lack one function each, so that coverage matters.
  std::vector<std::pair<std::string, std::string>> labels;
  for (int s = 0; s < 60; ++s) {
    for (int f = 0; f < 6; ++f) {
      if (s < 12 && f == s % 6) continue;
      labels.emplace_back("s" + std::to_string(s), "f" + std::to_string(f));
    }
  }
  for (std::size_t max_pairs : {std::size_t{400}, std::size_t{2000}, std::size_t{8000}}) {
    const std::vector<std::size_t> chosen = sample_library(labels, max_pairs, 5);
    CHECK(std::is_sorted(chosen.begin(), chosen.end()));
    std::map<std::string, int> per_style, styles_with_function;
    for (std::size_t i : chosen) ++per_style[labels[i].first], ++styles_with_function[labels[i].second];
    std::map<std::string, int> style_size;
    for (const auto& l : labels) ++style_size[l.first];
    std::size_t same_function = 0;
    for (const auto& [style, count] : per_style) CHECK(count == style_size[style]);  // whole styles
    for (const auto& [function, count] : styles_with_function) same_function += static_cast<std::size_t>(count * (count - 1) / 2);
    CHECK(same_function <= max_pairs - std::min<std::size_t>(20000, max_pairs / 4));
    CHECK(styles_with_function.size() == 6);
    for (const auto& [function, count] : styles_with_function) CHECK(count >= 8);  // the bound has room for 8 styles of each
    CHECK(sample_library(labels, max_pairs, 5) == chosen);  // seeded
  }
  // Weights from a sample against every pair: 40 styles × 6 functions, 3D descriptors.
  FeatureOptions o;
  o.outline = false;
  o.descriptor_bins = 8;
  MemoryLibrary store;
  fill_library(store, 40, 6, o);
  const ModelOptions model_options{.metrics = MetricSet::kDescriptors, .threads = 2};
  auto full = learn_library_model(store, o, {.model = model_options, .max_pairs = 1 << 20});
  auto sampled = learn_library_model(store, o, {.model = model_options, .max_pairs = 4000});
  REQUIRE(full.ok());
  REQUIRE(sampled.ok());
  CHECK_FALSE(full->learning.sampled);
  CHECK(sampled->learning.sampled);
  CHECK(sampled->learning.pairs <= 4000);
  CHECK(sampled->learning.sample_styles < 40);
  CHECK(sampled->learning.sample_shapes == 6 * sampled->learning.sample_styles);
  const Eigen::VectorXd& a = full->metric.weights.weight;
  const Eigen::VectorXd& b = sampled->metric.weights.weight;
  const double error = (b - a).norm() / a.norm();
  MESSAGE("sampled weights: relative error " << error);
  CHECK(error < 0.10);
  CHECK(error > 0.0);  // it is a sample: the weights are estimates
}

TEST_CASE("library model: the kept blob round-trips, and damaged or truncated blobs are refused") {
  FeatureOptions o;
  o.outline = false;
  o.descriptor_bins = 8;
  MemoryLibrary store;
  fill_library(store, 4, 3, o);
  auto learned = learn_library_model(store, o, {.model = {.metrics = MetricSet::kDescriptors, .threads = 1}});
  REQUIRE(learned.ok());
  const std::vector<std::uint8_t> bytes = serialize(*learned);
  auto back = deserialize_library_model(bytes);
  REQUIRE_MESSAGE(back.ok(), back.status().to_string());
  CHECK(serialize(*back) == bytes);
  CHECK(back->learning.library_shapes == 12);
  for (std::size_t cut : {std::size_t{0}, std::size_t{3}, bytes.size() / 2, bytes.size() - 1}) {
    CHECK_FALSE(deserialize_library_model(std::span(bytes.data(), cut)).ok());
  }
  std::vector<std::uint8_t> flipped = bytes;
  flipped[bytes.size() / 2] ^= 0x10;
  CHECK(deserialize_library_model(flipped).status().code() == ErrorCode::kCorrupted);
  std::vector<std::uint8_t> other = bytes;
  other[0] = 'X';
  CHECK_FALSE(deserialize_library_model(other).ok());
  // Version 2 (same layout) with 3D descriptors: sampled before DescriptorSet version 2, refused.
  REQUIRE(bytes[4] == LibraryModel::kVersion);
  const Status refused = deserialize_library_model(test::with_version(bytes, 2)).status();
  CHECK(refused.code() == ErrorCode::kUnsupported);
  CHECK(refused.message().find("library model: version 2 holds 3D descriptors") != std::string::npos);
}

namespace {

/// A store that fails every add_all after the first `allowed` (a merge cut short), forwarding
/// the rest to a MemoryLibrary.
class FailingAfter final : public LibraryStore {
 public:
  explicit FailingAfter(std::size_t allowed) : allowed_(allowed) {}
  MemoryLibrary inner;
  std::size_t allowed_;
  Result<std::int64_t> find(const std::string& sha, const FeatureOptions& o) const override { return inner.find(sha, o); }
  Result<std::int64_t> add(const LibraryShape& s) override { return inner.add(s); }
  Result<std::vector<std::int64_t>> add_all(std::span<const LibraryShape> shapes) override {
    if (allowed_ == 0) return Status(ErrorCode::kIoError, "disk full");
    --allowed_;
    return inner.add_all(shapes);
  }
  Result<std::size_t> remove_source(const std::string& source) override { return inner.remove_source(source); }
  Status scan(const LibraryFilter& f, const std::function<Status(LibraryShape&&)>& visit) const override { return inner.scan(f, visit); }
  Status put_blob(const std::string& name, std::span<const std::uint8_t> bytes) override { return inner.put_blob(name, bytes); }
  Result<std::optional<std::vector<std::uint8_t>>> get_blob(const std::string& name) const override { return inner.get_blob(name); }
  Status put_index(const std::string& index, std::span<const std::uint8_t> space, std::span<const IndexEntry> entries) override {
    return inner.put_index(index, space, entries);
  }
  Status scan_index(const std::string& index, std::span<const std::int32_t> lists, const std::function<Status(IndexEntry&&)>& visit) const override {
    return inner.scan_index(index, lists, visit);
  }
};

/// (source, sha256, style, function, options key, feature blob) of every shape, in id order.
std::vector<std::string> shape_rows(const LibraryStore& store) {
  std::vector<std::string> rows;
  REQUIRE(store.scan({}, [&](LibraryShape&& s) {
    const std::vector<std::uint8_t> blob = serialize_features(s.features, s.options);
    rows.push_back(s.source + "|" + s.sha256 + "|" + s.style + "|" + s.function + "|" + s.options_key + "|" + std::string(blob.begin(), blob.end()));
    return Status();
  }).ok());
  return rows;
}

}  // namespace

TEST_CASE("library merge: shards merged in order give the whole library, a cut-short merge resumes, nothing is added twice") {
  FeatureOptions o;
  o.outline = false;
  o.descriptor_bins = 8;
  MemoryLibrary whole;
  fill_library(whole, 5, 3, o);  // 15 shapes
  // Three shards of the same shapes in order (5, 5, 5), the last one sharing a shape with the first.
  MemoryLibrary shards[3];
  int n = 0;
  REQUIRE(whole.scan({}, [&](LibraryShape&& s) {
    s.id = 0;
    REQUIRE(shards[n++ / 5].add(s).ok());
    if (n == 1) REQUIRE(shards[2].add(s).ok());  // also in the last shard: merged once
    return Status();
  }).ok());
  MemoryLibrary merged;
  std::size_t added = 0, skipped = 0;
  for (const MemoryLibrary& shard : shards) {
    auto counts = merge_library(shard, merged, 2);
    REQUIRE_MESSAGE(counts.ok(), counts.status().to_string());
    added += counts->added;
    skipped += counts->skipped;
  }
  CHECK(added == 15);
  CHECK(skipped == 1);
  CHECK(shape_rows(merged) == shape_rows(whole));
  auto again = merge_library(shards[1], merged);
  REQUIRE(again.ok());
  CHECK(again->added == 0);
  CHECK(again->skipped == 5);
  CHECK(shape_rows(merged) == shape_rows(whole));

  // Cut short after two batches of 4: those 8 shapes stay; the rerun adds the other 7 once.
  FailingAfter target(2);
  auto cut = merge_library(whole, target, 4);
  CHECK(cut.status().code() == ErrorCode::kIoError);
  CHECK(shape_rows(target).size() == 8);
  target.allowed_ = 100;
  auto resumed = merge_library(whole, target, 4);
  REQUIRE(resumed.ok());
  CHECK(resumed->added == 7);
  CHECK(resumed->skipped == 8);
  CHECK(shape_rows(target) == shape_rows(whole));

  CHECK(merge_library(whole, whole).status().code() == ErrorCode::kInvalidArgument);
  CHECK(merge_library(shards[0], merged, 0).status().code() == ErrorCode::kInvalidArgument);
}

TEST_CASE("library as a model: a library learned from every pair is the model file train_model makes, and the pair bound is kept") {
  FeatureOptions o;
  o.outline = false;
  o.descriptor_bins = 8;
  MemoryLibrary store;
  std::vector<TrainingShape> shapes = fill_library(store, 4, 3, o);
  const ModelOptions mo{.metrics = MetricSet::kDescriptors, .threads = 1};
  auto learned = learn_library_model(store, o, {.model = mo});
  REQUIRE(learned.ok());
  auto held = library_as_model(store, *learned, 1000, 1);
  REQUIRE_MESSAGE(held.ok(), held.status().to_string());
  auto trained = train_model(shapes, o, mo);
  REQUIRE(trained.ok());
  CHECK(serialize(*held) == serialize(*trained));  // shapes, labels, D_f, weights, consistency: byte for byte
  // 12 shapes are 66 pairs.
  CHECK(library_as_model(store, *learned, 66, 1).ok());
  CHECK(library_as_model(store, *learned, 65, 1).status().code() == ErrorCode::kLimitExceeded);
  // Another metric's weights are used as given (not learned again), and a mismatched metric is refused.
  Model other = learned->metric;
  other.weights.weight *= 2.0;
  auto reweighted = model_with_metric(shapes, other, 1);
  REQUIRE(reweighted.ok());
  CHECK(reweighted->combined.isApprox(2.0 * trained->combined, 1e-12));
  Model outline_metric = other;
  outline_metric.metric_set = MetricSet::kOutline;
  CHECK_FALSE(model_with_metric(shapes, outline_metric, 1).ok());
}
