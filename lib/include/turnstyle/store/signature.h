// Compact shape signatures and the coarse lists of a library index (issue 39): a few dozen
// bytes per shape whose distances rank shapes close to how D_f does, so that a query reads the
// signatures of a few lists and the features of a few candidates instead of the library.
//
// A shape's embedding is D_f unrolled: D_f = Σ_m w_m d_m, and each descriptor metric d_m is an
// L1 distance of mean histograms (thresholded by the measurement error), ShapeDNA a weighted
// L1 and the ADF signature a mean L1 — so the concatenation of w_m-scaled histograms and
// vectors has ‖E(a) − E(b)‖₁ = D_f up to the thresholds. Outline metrics (CTIW) have no such
// form; their block is the curve at 16 evenly spaced samples, scaled likewise (a proxy). The
// signature is E projected on its leading principal directions (learned from a sample of the
// library), quantized to int8; the lists are k-means cells of the signatures' leading
// directions (an inverted-file index). Candidates found this way are re-ranked with the exact D_f by the queries.
#pragma once
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "turnstyle/base/status.h"
#include "turnstyle/decide/model.h"
#include "turnstyle/shape/feature_blob.h"

namespace turnstyle {

/// E(features) under `metric`'s weights (metric_names order, see above); error when the
/// features lack what the metric set compares.
Result<Eigen::VectorXd> signature_embedding(const Model& metric, const ShapeFeatures& features);

/// How a signature space is learned.
struct SignatureOptions {
  int dimensions = 256;          ///< principal directions kept (fewer when E or the sample is smaller; at most 1024)
  int list_dimensions = 64;      ///< the leading directions the coarse lists are fitted in
  std::size_t lists = 0;         ///< coarse lists; 0 = ⌈√n⌉ for n indexed shapes, at most 4096
  std::size_t probes = 16;       ///< lists a query reads by default
  std::size_t sample = 4096;     ///< shapes the principal directions are learned from (at most)
  int kmeans_iterations = 12;
  std::uint64_t seed = 1;
};

/// The learned space: E → centred, projected, scaled to int8; the lists' centroids in it.
struct SignatureSpace {
  static constexpr std::uint32_t kVersion = 1;
  static constexpr FormatVersions kFormat{"TSSX", "signature index", kVersion, 1, 1};
  MetricSet metric_set = MetricSet::kDescriptors;
  FeatureOptions features;
  std::uint32_t metric_crc = 0;  ///< CRC-32C of the library model blob it was built under, before the blob's CRC (stale when it differs)
  Eigen::VectorXd mean;          ///< of E over the sample
  Eigen::MatrixXf projection;    ///< dimensions × |E|: principal directions (single precision: what encoding 10⁶ shapes costs)
  Eigen::VectorXd step;          ///< per dimension: one int8 step in projected units
  Eigen::MatrixXf centroids;     ///< lists × the leading list dimensions, in projected units
  std::size_t probes = 16;
  std::size_t indexed = 0;       ///< shapes indexed when it was built
  int dimensions() const { return static_cast<int>(projection.rows()); }
  std::size_t lists() const { return static_cast<std::size_t>(centroids.rows()); }
};

/// A shape's signature: E projected and quantized (dimensions int8 codes).
using SignatureCode = std::vector<std::int8_t>;

/// Learning a space is two calls: principal_space from a sample of embeddings (one per row:
/// mean, projection, steps; kInvalidArgument for fewer than 2 rows), then fit_lists on codes
/// encoded with it.
Result<SignatureSpace> principal_space(const Eigen::MatrixXd& sample, const SignatureOptions& options);
/// `lists` centroids of `codes` (0: ⌈√n⌉; k-means, seeded k-means++, on a seeded subsample of
/// at most 64 codes per list) into `space`.
Status fit_lists(SignatureSpace& space, std::span<const SignatureCode> codes, std::size_t lists, const SignatureOptions& options);

/// The signatures of embeddings, one per row (one product for all).
std::vector<SignatureCode> encode_signatures(const SignatureSpace& space, const Eigen::MatrixXd& embeddings);
/// The signature of embedding `e`.
SignatureCode encode_signature(const SignatureSpace& space, const Eigen::VectorXd& e);
/// A code back in projected units.
Eigen::VectorXf decode_signature(const SignatureSpace& space, std::span<const std::int8_t> code);
/// Squared distance between a query in projected units and a stored code.
float signature_distance(const SignatureSpace& space, const Eigen::VectorXf& query, std::span<const std::int8_t> code);
/// The list whose centroid is nearest to each row of `points` (projected units; the lists
/// read the leading dimensions of their centroids).
std::vector<std::int32_t> nearest_lists(const SignatureSpace& space, const Eigen::MatrixXf& points);
/// nearest_lists of one point.
std::int32_t nearest_list(const SignatureSpace& space, const Eigen::VectorXf& query);
/// The `probes` lists nearest to `query`, nearest first.
std::vector<std::int32_t> probe_lists(const SignatureSpace& space, const Eigen::VectorXf& query, std::size_t probes);

std::vector<std::uint8_t> serialize(const SignatureSpace& space);
Result<SignatureSpace> deserialize_signature_space(std::span<const std::uint8_t> bytes);

}  // namespace turnstyle
