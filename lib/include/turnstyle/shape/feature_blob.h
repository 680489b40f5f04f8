// One shape's features as a versioned, checksummed blob ("TSFB"): what a library store keeps
// per shape and what other processes (a batch worker, a binding) hand back. The blob carries
// the feature options it was computed with, so a reader can refuse features made otherwise.
// The model file stores its shapes with the same codec (write_shape_features).
#pragma once
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "turnstyle/base/bytes.h"
#include "turnstyle/base/limits.h"
#include "turnstyle/base/status.h"
#include "turnstyle/shape/features.h"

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
/// The versions of a file format that carries feature options (the feature blob, the model,
/// the library model): one gate reads them all, so a format bump edits one constant.
struct FormatVersions {
  char magic[5];                    ///< four bytes and a NUL: "TSFB", "TSMD", "TSLM"
  const char* name;                 ///< "feature blob", "model", "library model": named in errors
  std::uint32_t current;            ///< written by this build; versions 1 … current are read
  std::uint32_t descriptors_since;  ///< older files hold 3D descriptors sampled before DescriptorSet 2
  std::uint32_t spectral_since;     ///< older files hold a spectral block of ShapeDNA alone
};
inline constexpr FormatVersions kFeatureBlobFormat{"TSFB", "feature blob", kFeatureBlobVersion, 2, 3};

/// The head of every such file: magic, `format.current`, the feature options.
void write_format_header(ByteWriter& w, const FormatVersions& format, const FeatureOptions& options);
/// The gate of every such file: checks the magic, reads the version (kUnsupported outside 1 … current),
/// verifies the CRC (kCorrupted) and reads the feature options into `options`; a file older
/// than descriptors_since whose options hold 3D descriptors, or older than spectral_since
/// whose options hold spectral features, is kUnsupported ("compute its features again"): its
/// features would not compare with this build's. Returns the version.
Result<std::uint32_t> read_format_header(ByteReader& r, const FormatVersions& format, FeatureOptions& options);
void write_shape_features(ByteWriter& w, const ShapeFeatures& features);
/// Features as written by write_shape_features, checked against `options`' array sizes.
Result<ShapeFeatures> read_shape_features(ByteReader& r, const FeatureOptions& options);

}  // namespace turnstyle
