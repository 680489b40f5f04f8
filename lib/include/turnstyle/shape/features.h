// The features of one shape, as every later layer sees them: what to compute (FeatureOptions)
// and what was computed (ShapeFeatures: outline curve §7.5.1, local descriptors and D2 §7.4.2,
// ShapeDNA §3.4.3, the ADF signature). No mesh: a model, a library and a feature blob hold
// these alone. The Processor (pipeline/processor.h) computes them.
#pragma once
#include <cstdint>
#include <optional>
#include <string>
#include <vector>
#include <Eigen/Core>
#include "turnstyle/shape/curves.h"
#include "turnstyle/shape/descriptors.h"

namespace turnstyle {

/// What to compute for each shape; a Model stores the options its features were made with.
struct FeatureOptions {
  bool outline = true;          ///< symmetry axis + outline curve (§7.5.1)
  bool descriptors = true;      ///< the 56 local descriptors + D2 (§7.4.2)
  bool spectral = false;        ///< eigenbasis → ShapeDNA (§3.4.3) and the ADF signature (diffusion.h)
  int outline_samples = 128;    ///< points per outline curve
  int ctiw_resolution = 2;      ///< CtiwOptions::resolution for outline distances
  int shape_dna_count = 30;     ///< non-zero eigenvalues kept
  int descriptor_base_points = 1000;
  int descriptor_bins = 32;
  std::uint64_t seed = 11;
  /// Worker threads inside one shape's stages (0 = hardware concurrency).
  unsigned threads = 0;

  friend bool operator==(const FeatureOptions&, const FeatureOptions&) = default;
};

/// Everything the decide stage and a model need of one shape (no mesh).
struct ShapeFeatures {
  std::optional<Curve> outline;  ///< outline_samples × 2, unit height
  double symmetry_score = 0.0;
  std::optional<DescriptorSet> descriptors;
  std::optional<Eigen::VectorXd> shape_dna;
  std::optional<Eigen::VectorXd> adf_signature;  ///< kAdfSignatureSize values, with shape_dna
};

/// Whether one scan's features can be trusted, and why not (issue 37): what preparing the mesh
/// did to it and what the outline and descriptor stages could not resolve, one note each.
/// Computed per scan (pipeline/verdict.h); not stored with the features.
struct FeatureVerdict {
  bool outline_trusted = true;      ///< false: the outline describes a solid this piece is not
  bool descriptors_trusted = true;  ///< false: the mesh does not resolve the descriptors' radii
  std::vector<std::string> notes;   ///< e.g. "welded 552 vertices: 176 components became 4"
  bool trusted() const { return outline_trusted && descriptors_trusted; }
};

}  // namespace turnstyle
