// A library of synthesized shapes (no meshes) in memory, learned from every pair: what the
// signature index and the library neighbourhood tests query.
#pragma once
#include <cstdio>
#include <string>
#include <vector>

#include <doctest/doctest.h>

#include "turnstyle/store/library.h"
#include "turnstyle/store/library_model.h"
#include "turnstyle/synth/synthetic.h"

namespace turnstyle::test {

/// The feature options of the synthesized shapes: 3D descriptors, no spectral stage.
inline const FeatureOptions kSyntheticLibraryOptions = metric_feature_options(MetricSet::kDescriptors, false);

/// A distinct sha256-shaped text per shape.
inline std::string synthetic_sha(int i) {
  char buf[65];
  std::snprintf(buf, sizeof buf, "%064x", i + 1);
  return buf;
}

struct SyntheticLibrary {
  MemoryLibrary store;
  LibraryModel model;
};

/// `styles` × `functions` shapes: style "sS", function "fF", source "syn/S_F", the synthetic
/// features of seed 7; learned from every pair (3D descriptors) and the model kept.
inline void fill_synthetic_library(SyntheticLibrary& out, int styles, int functions) {
  std::vector<LibraryShape> shapes;
  for (int s = 0; s < styles; ++s) {
    for (int f = 0; f < functions; ++f) {
      shapes.push_back({0, "syn/" + std::to_string(s) + "_" + std::to_string(f), synthetic_sha(s * functions + f), "s" + std::to_string(s),
                        "f" + std::to_string(f), kSyntheticLibraryOptions,
                        synth::synthetic_shape_features(s, f, kSyntheticLibraryOptions, 7)});
    }
  }
  REQUIRE(out.store.add_all(shapes).ok());
  LibraryLearningOptions lo;
  lo.model.metrics = MetricSet::kDescriptors;
  lo.model.threads = 2;
  auto model = learn_library_model(out.store, kSyntheticLibraryOptions, lo);
  REQUIRE_MESSAGE(model.ok(), model.status().to_string());
  REQUIRE(save_library_model(out.store, *model).ok());
  out.model = std::move(*model);
}

inline SyntheticLibrary synthetic_library(int styles, int functions) {
  SyntheticLibrary out;
  fill_synthetic_library(out, styles, functions);
  return out;
}

}  // namespace turnstyle::test
