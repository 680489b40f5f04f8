// A shape's features as a library stores them (issue 39, compact stored features): "TSFC", the
// feature blob's body with its descriptor histograms Rice-coded. The histograms lie on the
// histogram grid (descriptors.h: multiples of 1 / kHistogramGrid), so they are kept as integers,
// without loss: per descriptor and bin, the sum of the two samplings' values (coded as its
// difference from the previous bin's) and their difference (the sampling noise), each row in a
// Rice code with its own shift. 3.0 KB a real crown, 5.0 KB a synthesized 3D shape, against 29 KB for the feature blob
// (serialize_features), which stays the format that processes hand each other.
#pragma once
#include <cstdint>
#include <span>
#include <vector>

#include "turnstyle/base/limits.h"
#include "turnstyle/base/status.h"
#include "turnstyle/shape/feature_blob.h"

namespace turnstyle::io {

/// Version of the compact layout (after the magic).
inline constexpr std::uint32_t kCompactFeatureVersion = 1;
inline constexpr FormatVersions kCompactFeatureFormat{"TSFC", "compact feature blob", kCompactFeatureVersion, 1, 1};

/// "TSFC", version, feature options, the features without their histograms (as in the
/// feature blob), a flag, the histogram codes (length-prefixed: per descriptor its range of
/// non-zero bins and two shifts in 5 bits each, then the range's sum residuals and differences,
/// zigzagged, least significant bit first), CRC-32C. kInvalidArgument when a histogram value is off the histogram grid (features not
/// made by compute_descriptors, or by a build before the grid): store the feature blob then.
Result<std::vector<std::uint8_t>> encode_compact_features(const ShapeFeatures& features, const FeatureOptions& options);
/// Reads a compact blob: the feature blob's checks (magic, version, CRC, option ranges, array
/// sizes against the options), then the codes: they hold 57 × bins values of each kind, and
/// every value they give lies on the grid in [0, 1] (kCorrupted otherwise). At most
/// limits.max_input_bytes.
Result<FeatureBlob> decode_compact_features(std::span<const std::uint8_t> bytes, const Limits& limits = {});

/// What a store keeps for one shape: the compact blob when the histograms lie on the grid,
/// the feature blob otherwise; either decodes to exactly these features.
std::vector<std::uint8_t> stored_features(const ShapeFeatures& features, const FeatureOptions& options);
/// Reads either form (by its magic).
Result<FeatureBlob> read_stored_features(std::span<const std::uint8_t> bytes, const Limits& limits = {});

}  // namespace turnstyle::io
