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
  if (seed % 2 == 0) {  // on the histogram grid, as computed histograms are: a store may keep these compactly
    d.first = round_to_histogram_grid(d.first);
    d.second = round_to_histogram_grid(d.second);
  }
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
  // Scans by style (a replacement's candidate styles).
  CHECK(ids_of({.styles = {"setC"}}) == *added);
  CHECK(ids_of({.functions = {"pawn"}, .styles = {"setA", "setC"}}) == std::vector<std::int64_t>{ids[0], ids[2]});
  // Signature indexes: put_index replaces every entry, labels come from the shapes, scans go
  // list by list in the order asked and by id within a list.
  auto entries_of = [&](const std::string& index, std::vector<std::int32_t> lists) {
    std::vector<IndexEntry> out;
    REQUIRE(store.scan_index(index, lists, [&](IndexEntry&& e) { return out.push_back(std::move(e)), Status(); }).ok());
    return out;
  };
  CHECK(entries_of("index a", {}).empty());
  const std::vector<IndexEntry> put = {{ids[3], 1, "ignored", "ignored", {3}}, {ids[0], 1, "", "", {0, 1}}, {ids[2], 0, "", "", {-2}}};
  REQUIRE(store.put_index("index a", std::vector<std::uint8_t>{5, 6}, put).ok());
  CHECK(**store.get_blob("index a") == std::vector<std::uint8_t>{5, 6});
  std::vector<IndexEntry> got = entries_of("index a", {1, 0});
  REQUIRE(got.size() == 3);
  CHECK(got[0].id == ids[0]);
  CHECK(got[0].code == std::vector<std::int8_t>{0, 1});
  CHECK(got[1].id == ids[3]);
  CHECK(got[1].style == "setB");
  CHECK(got[1].function == "pawn");
  CHECK(got[2].id == ids[2]);
  CHECK(got[2].list == 0);
  CHECK(entries_of("index a", {7}).empty());
  CHECK(entries_of("index b", {}).empty());
  // A shape not stored, or one twice: refused, the index as it was.
  const std::vector<IndexEntry> bad = {{ids[0], 0, "", "", {1}}, {999999, 0, "", "", {1}}};
  CHECK(store.put_index("index a", std::vector<std::uint8_t>{9}, bad).code() == ErrorCode::kInvalidArgument);
  const std::vector<IndexEntry> twice = {{ids[0], 0, "", "", {1}}, {ids[0], 1, "", "", {1}}};
  CHECK_FALSE(store.put_index("index a", std::vector<std::uint8_t>{9}, twice).ok());
  CHECK(entries_of("index a", {}).size() == 3);
  CHECK(**store.get_blob("index a") == std::vector<std::uint8_t>{5, 6});
  // A shape added with entries gets them in its transaction, with its id and labels; an add
  // that is refused leaves none.
  LibraryShape indexed{0, "batch/c.glb", fake_sha256(30), "setD", "queen", o, synthetic_features(30, o)};
  indexed.index_entries = {{"index a", {0, 2, "", "", {4, 4}}}};
  auto indexed_id = store.add(indexed);
  REQUIRE_MESSAGE(indexed_id.ok(), indexed_id.status().to_string());
  got = entries_of("index a", {2});
  REQUIRE(got.size() == 1);
  CHECK(got[0].id == *indexed_id);
  CHECK(got[0].style == "setD");
  CHECK(got[0].function == "queen");
  indexed.source = "batch/d.glb";  // same input and options: refused
  CHECK_FALSE(store.add(indexed).ok());
  CHECK(entries_of("index a", {2}).size() == 1);
  REQUIRE(store.scan({.ids = std::vector<std::int64_t>{*indexed_id}}, [&](LibraryShape&& s) {
                 CHECK(s.index_entries.empty());
                 return Status();
               })
              .ok());
  // Removing a shape removes its entries.
  CHECK(*store.remove_source("batch/c.glb") == 1);
  CHECK(entries_of("index a", {2}).empty());
  CHECK(*store.remove_source("shapes/0.glb") == 2);  // ids[0] and ids[3]
  got = entries_of("index a", {});
  REQUIRE(got.size() == 1);
  CHECK(got[0].id == ids[2]);
}

}  // namespace turnstyle::test
