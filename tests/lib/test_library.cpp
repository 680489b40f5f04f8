// Feature blobs (feature_blob.h) and the in-memory library store (library.h).
#include <string>
#include <vector>

#include <doctest/doctest.h>

#include "support/library_contract.h"
#include "turnstyle/feature_blob.h"
#include "turnstyle/model.h"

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
  other_version[4] = 2;
  CHECK(deserialize_features(other_version).status().code() == ErrorCode::kUnsupported);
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
