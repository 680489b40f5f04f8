// The contract every LibraryStore keeps (library.h), as a function a test runs on each store:
// ids in adding order, find by input and options, a second add of the same refused, removal
// by source, and visits that stop at the visitor's error. Also synthetic features for stores.
#pragma once
#include <string>

#include <doctest/doctest.h>

#include "turnstyle/descriptors.h"
#include "turnstyle/feature_blob.h"
#include "turnstyle/library.h"
#include "turnstyle/random.h"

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
}

}  // namespace turnstyle::test
