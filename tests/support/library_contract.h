// The contract every LibraryStore keeps (library.h), as a function a test runs on each store:
// ids in adding order, find by input and options, a second add of the same refused, removal
// by source, and visits that stop at the visitor's error. Also synthetic features for stores.
#pragma once
#include <string>

#include <doctest/doctest.h>

#include "turnstyle/base/random.h"
#include "turnstyle/shape/descriptors.h"
#include "turnstyle/shape/feature_blob.h"
#include "turnstyle/spectral/diffusion.h"
#include "turnstyle/store/library.h"

namespace turnstyle::test {

/// Features with every part filled from `seed` (not a real shape's: stores do not look).
inline ShapeFeatures synthetic_features(std::uint64_t seed, const FeatureOptions& o) {
  Rng rng(seed);
  ShapeFeatures f;
  Eigen::MatrixXd outline(o.outline_samples, 2);
  for (Eigen::Index i = 0; i < outline.rows(); ++i) {
    const double t = static_cast<double>(i) / static_cast<double>(outline.rows() - 1);
    outline(i, 0) = 0.2 + 0.3 * rng.uniform();
    outline(i, 1) = t;
  }
  f.outline = outline;
  f.symmetry_score = rng.uniform();
  DescriptorSet d;
  d.bins = o.descriptor_bins;
  d.first = Eigen::MatrixXd::NullaryExpr(kDescriptorCount, o.descriptor_bins, [&] { return rng.uniform(); });
  d.second = Eigen::MatrixXd::NullaryExpr(kDescriptorCount, o.descriptor_bins, [&] { return rng.uniform(); });
  f.descriptors = d;
  f.shape_dna = Eigen::VectorXd::NullaryExpr(o.shape_dna_count, [&] { return rng.uniform(0, 100); });
  f.adf_signature = Eigen::VectorXd::NullaryExpr(kAdfSignatureSize, [&] { return rng.uniform(-3, 3); });
  return f;
}

/// A 64-hex-digit digest that differs per `n`.
inline std::string fake_sha256(int n) {
  std::string s(64, '0');
  const std::string tail = std::to_string(n);
  s.replace(64 - tail.size(), tail.size(), tail);
  return s;
}

inline void check_library_contract(LibraryStore& store) {
  FeatureOptions o;
  FeatureOptions other = o;
  other.descriptor_bins = 16;
  std::vector<std::int64_t> ids;
  for (int i = 0; i < 6; ++i) {
    LibraryShape s{0, "shapes/" + std::to_string(i % 3) + ".glb", fake_sha256(i), i % 2 == 0 ? "setA" : "setB", "pawn", i < 5 ? o : other,
                   synthetic_features(static_cast<std::uint64_t>(i), i < 5 ? o : other)};
    if (i == 4) s.style = "";  // an unlabelled scan
    auto id = store.add(s);
    REQUIRE_MESSAGE(id.ok(), id.status().to_string());
    if (!ids.empty()) CHECK(*id > ids.back());
    ids.push_back(*id);
  }
  // find: by input and options only.
  CHECK(*store.find(fake_sha256(2), o) == ids[2]);
  CHECK(*store.find(fake_sha256(2), other) == 0);
  CHECK(*store.find(fake_sha256(5), other) == ids[5]);
  CHECK(*store.find(fake_sha256(99), o) == 0);
  // The same input and options again: refused, nothing changes.
  LibraryShape again{0, "elsewhere.glb", fake_sha256(1), "setX", "rook", o, synthetic_features(1, o)};
  CHECK(store.add(again).status().code() == ErrorCode::kInvalidArgument);
  // Bad shapes refused.
  again.sha256 = "ABC";
  CHECK(store.add(again).status().code() == ErrorCode::kInvalidArgument);
  again.sha256 = fake_sha256(50);
  again.source = "";
  CHECK(store.add(again).status().code() == ErrorCode::kInvalidArgument);
  // Visits in id order, with everything as stored.
  std::vector<std::int64_t> seen;
  REQUIRE(store.for_each([&](const LibraryShape& s) {
                 seen.push_back(s.id);
                 const auto i = static_cast<int>(seen.size()) - 1;
                 CHECK(s.sha256 == fake_sha256(i));
                 CHECK(s.source == "shapes/" + std::to_string(i % 3) + ".glb");
                 CHECK(s.options == (i < 5 ? o : other));
                 const ShapeFeatures expected = synthetic_features(static_cast<std::uint64_t>(i), i < 5 ? o : other);
                 CHECK(*s.features.outline == *expected.outline);
                 CHECK(s.features.descriptors->second == expected.descriptors->second);
                 CHECK(*s.features.shape_dna == *expected.shape_dna);
                 CHECK(*s.features.adf_signature == *expected.adf_signature);
                 CHECK(s.features.symmetry_score == expected.symmetry_score);
                 return Status();
               })
              .ok());
  CHECK(seen == ids);
  int visits = 0;
  const Status stopped = store.for_each([&](const LibraryShape&) {
    return ++visits == 2 ? Status(ErrorCode::kInvalidArgument, "enough") : Status();
  });
  CHECK(stopped.code() == ErrorCode::kInvalidArgument);
  CHECK(visits == 2);
  // Summary and the training set of one option set: labelled shapes only.
  auto summary = summarize(store);
  REQUIRE(summary.ok());
  CHECK(summary->shapes == 6);
  CHECK(summary->by_style.at("") == 1);
  CHECK(summary->by_options.at(feature_options_key(o)) == 5);
  auto training = training_shapes(store, o);
  REQUIRE(training.ok());
  CHECK(training->size() == 4);
  CHECK((*training)[0].path == "shapes/0.glb");
  CHECK(training_shapes(store, FeatureOptions{.seed = 5}).status().code() == ErrorCode::kInvalidArgument);
  // Removal by source.
  CHECK(*store.remove_source("shapes/1.glb") == 2);
  CHECK(*store.remove_source("shapes/1.glb") == 0);
  CHECK(*store.find(fake_sha256(1), o) == 0);
  CHECK(summarize(store)->shapes == 4);
  // Scans: by options, labels, functions and ids, always in id order, once each.
  auto ids_of = [&](const LibraryFilter& filter) {
    std::vector<std::int64_t> out;
    REQUIRE(store.scan(filter, [&](const LibraryShape& s) { return out.push_back(s.id), Status(); }).ok());
    return out;
  };
  CHECK(ids_of({.options = feature_options_key(other)}) == std::vector<std::int64_t>{ids[5]});
  CHECK(ids_of({.options = feature_options_key(o), .labelled = true}) == std::vector<std::int64_t>{ids[0], ids[2], ids[3]});
  CHECK(ids_of({.functions = {"rook"}}).empty());
  CHECK(ids_of({.functions = {"rook", "pawn"}}).size() == 4);
  CHECK(ids_of({.ids = std::vector<std::int64_t>{ids[3], ids[0], ids[3], ids[1]}}) == std::vector<std::int64_t>{ids[0], ids[3]});
  CHECK(ids_of({.ids = std::vector<std::int64_t>{}}).empty());
  CHECK(ids_of({.functions = {"pawn"}, .ids = std::vector<std::int64_t>{ids[2], ids[5]}, .labelled = true}) == std::vector<std::int64_t>{ids[2], ids[5]});
  // Labels only: no features read.
  int label_visits = 0;
  REQUIRE(store.scan({.features = false}, [&](const LibraryShape& s) {
                 ++label_visits;
                 CHECK_FALSE(s.features.outline.has_value());
                 CHECK_FALSE(s.features.descriptors.has_value());
                 CHECK(s.function == "pawn");
                 CHECK(s.source.rfind("shapes/", 0) == 0);
                 CHECK(s.options_key == feature_options_key(s.id == ids[5] ? other : o));
                 return Status();
               })
              .ok());
  CHECK(label_visits == 4);
  // add_all: every shape or none.
  std::vector<LibraryShape> batch = {{0, "batch/a.glb", fake_sha256(20), "setC", "rook", o, synthetic_features(20, o)},
                                     {0, "batch/b.glb", fake_sha256(2), "setC", "king", o, synthetic_features(21, o)}};
  CHECK(store.add_all(batch).status().code() == ErrorCode::kInvalidArgument);  // the second is stored already
  CHECK(*store.find(fake_sha256(20), o) == 0);                                  // and the first was not kept
  batch[1].sha256 = fake_sha256(20);
  CHECK(store.add_all(batch).status().code() == ErrorCode::kInvalidArgument);  // twice in one batch
  batch[1].sha256 = fake_sha256(21);
  auto added = store.add_all(batch);
  REQUIRE_MESSAGE(added.ok(), added.status().to_string());
  REQUIRE(added->size() == 2);
  CHECK((*added)[0] > ids.back());
  CHECK((*added)[1] > (*added)[0]);
  CHECK(ids_of({.functions = {"rook"}}) == std::vector<std::int64_t>{(*added)[0]});
  // Named blobs: absent, stored, replaced.
  CHECK_FALSE(store.get_blob("model x")->has_value());
  const std::vector<std::uint8_t> first = {1, 2, 3}, second = {4};
  REQUIRE(store.put_blob("model x", first).ok());
  CHECK(**store.get_blob("model x") == first);
  REQUIRE(store.put_blob("model x", second).ok());
  CHECK(**store.get_blob("model x") == second);
  CHECK_FALSE(store.get_blob("model y")->has_value());
}

}  // namespace turnstyle::test
