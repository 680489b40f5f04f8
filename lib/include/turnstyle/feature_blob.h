// One shape's features as a versioned, checksummed blob ("TSFB"): what a library store keeps
// per shape and what other processes (a batch worker, a binding) hand back. The blob carries
// the feature options it was computed with, so a reader can refuse features made otherwise.
// The model file stores its shapes with the same codec (write_shape_features).
#pragma once
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "turnstyle/bytes.h"
#include "turnstyle/limits.h"
#include "turnstyle/processor.h"
#include "turnstyle/status.h"

namespace turnstyle {

/// Version of the blob layout (after the magic).
inline constexpr std::uint32_t kFeatureBlobVersion = 3;  ///< 2: DescriptorSet version 2's sampling; 3: the ADF signature

/// A shape's features with the options they were computed with.
struct FeatureBlob {
  FeatureOptions options;
  ShapeFeatures features;
};

/// "TSFB", version, the options that shape the features (threads excluded), the features,
/// CRC-32C.
std::vector<std::uint8_t> serialize_features(const ShapeFeatures& features, const FeatureOptions& options);
/// Reads a blob: magic, version (kUnsupported for another; version 1 only without
/// descriptors, versions 1–2 only without spectral features), CRC (kCorrupted), option
/// ranges, and every array against the options (outline samples × 2, 56 × bins histograms,
/// ShapeDNA count, kAdfSignatureSize), all finite; at most limits.max_input_bytes.
Result<FeatureBlob> deserialize_features(std::span<const std::uint8_t> bytes, const Limits& limits = {});

/// A canonical text of the options that shape the features (not `threads`): equal for two
/// option sets exactly when their features are interchangeable. E.g.
/// "outline=1 descriptors=1 spectral=0 samples=128 ctiw=2 dna=30 base=1000 bins=32 seed=11".
std::string feature_options_key(const FeatureOptions& options);

/// The codec inside blobs and model files: the options (flags, sizes, seed) and the
/// features, without magic or checksum.
void write_feature_options(ByteWriter& w, const FeatureOptions& options);
Result<FeatureOptions> read_feature_options(ByteReader& r);
/// A file of an older layout (blob 1, model and library model 1–2) is read only when its
/// options leave the 3D descriptors out: its histograms were sampled before DescriptorSet
/// version 2 and would not compare with this build's. kUnsupported, naming `what` and `version`.
Status check_older_descriptors(const FeatureOptions& options, const std::string& what, std::uint32_t version);
/// A file of a layout before the ADF signature (blob 1–2, model and library model 1–3) is read
/// only when its options leave the spectral features out: its spectral block holds ShapeDNA
/// alone. kUnsupported, naming `what` and `version`.
Status check_older_spectral(const FeatureOptions& options, const std::string& what, std::uint32_t version);
void write_shape_features(ByteWriter& w, const ShapeFeatures& features);
/// Features as written by write_shape_features, checked against `options`' array sizes.
Result<ShapeFeatures> read_shape_features(ByteReader& r, const FeatureOptions& options);

}  // namespace turnstyle
