// The 3D shape descriptors of thesis §7.4.2: at base points sampled uniformly on the surface,
// local curvatures, covariance eigenvalues and slippage coefficients at several radii
// (2×4 + 3×4 + 12×3 = 56 scalars per base point), gathered into soft histograms over two
// independent samplings; plus the D2 shape distribution (§3.2.2). A DescriptorSet is what a
// model stores instead of a mesh.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "turnstyle/mesh/mesh.h"
#include "turnstyle/mesh/neighborhood.h"
#include "turnstyle/spectral/spectral.h"

namespace turnstyle {

/// Number of local descriptors (56) and of all histogrammed descriptors (56 + D2).
inline constexpr int kLocalDescriptors = 56;
inline constexpr int kDescriptorCount = kLocalDescriptors + 1;
inline constexpr int kD2Descriptor = kLocalDescriptors;

/// Radii as fractions of the bounding-sphere radius (§7.4.2).
inline constexpr std::array<double, 4> kDescriptorRadii = {0.01, 0.04, 0.16, 0.64};
inline constexpr int kSlippageRadii = 3;  ///< slippage at the first three radii

/// Mesh vertices a ball must hold for its patch to be measured (the six coefficients of the
/// quadric that a curvature fit needs). With fewer, the surface in the ball is a few flat
/// facets — a coarse CAD mesh at the smallest radius — and curvature, covariance and slippage
/// would read the triangulation (facet edges), not the shape: such a radius is measured on the
/// smallest ball r·1.25^k that holds six (issue 18; docs/results.md, "Small patches on coarse
/// CAD meshes").
inline constexpr int kMinPatchVertices = 6;

/// Stable name of descriptor i, e.g. "curvature_min@0.04", "slippage_eig3@0.16",
/// "slippage_tshare0@0.01", "d2".
std::string descriptor_name(int i);

/// The 56 values at one base point: curvatures κ·r (min, max) and covariance eigenvalues / r²
/// at each radius, then for each slippage radius the 6 eigenvalues and the 6 translational
/// shares. Value ranges (the fixed histogram ranges): κ·r ∈ [−2, 2], covariance ∈ [0, 0.5],
/// slippage eigenvalues and shares ∈ [0, 1]. A radius whose ball holds fewer than
/// kMinPatchVertices mesh vertices is measured on the smallest ball r·1.25^k that holds them
/// (κ still times the r asked for: a curvature is one whatever the ball; covariance and
/// slippage relative to the ball measured); NaN where a patch was too sparse or no ball up to
/// 1.25 × the largest radius holds them.
/// `unresolved`, when given, says per radius whether the ball asked for held too few vertices.
using LocalDescriptors = Eigen::Matrix<double, kLocalDescriptors, 1>;
LocalDescriptors local_descriptors(const SurfaceNeighborhoods& neighborhoods, const Eigen::Vector3d& base,
                                   double bounding_radius, std::uint64_t salt = 0,
                                   std::array<bool, kDescriptorRadii.size()>* unresolved = nullptr);

/// Fixed histogram range of descriptor i.
std::pair<double, double> descriptor_range(int i);

/// Soft histogram of `values` over [lo, hi]: each value is a Gaussian of standard deviation
/// `sigma_bins` bin widths, integrated over every bin (mass outside the range is clamped into
/// the end bins); normalized to sum 1. NaNs are skipped. Empty input gives all zeros.
Eigen::VectorXd soft_histogram(std::span<const double> values, double lo, double hi, int bins, double sigma_bins = 1.0);

/// The grid of every stored histogram value: compute_descriptors rounds each bin to a multiple
/// of 1 / kHistogramGrid (a step of 1.5e-5, far below the sampling noise of a bin), so that a
/// store can keep the histograms as integers, losslessly (issue 39: compact stored features).
inline constexpr int kHistogramGrid = 65535;

/// `histograms` with every value rounded to the nearest multiple of 1 / kHistogramGrid
/// (values clamped to [0, 1]; NaN stays NaN). Idempotent.
Eigen::MatrixXd round_to_histogram_grid(const Eigen::MatrixXd& histograms);
/// Whether every value of `histograms` is a multiple of 1 / kHistogramGrid in [0, 1], exactly as
/// round_to_histogram_grid leaves it.
bool on_histogram_grid(const Eigen::MatrixXd& histograms);

struct DescriptorOptions {
  int base_points = 1000;        ///< per sampling (§7.4.2: two samplings of 1000)
  int bins = 32;
  double sigma_bins = 1.0;       ///< soft-histogram kernel width
  std::int64_t d2_pairs = 20000; ///< random point pairs for D2
  NeighborhoodOptions neighborhoods;
  std::uint64_t seed = 11;
  unsigned threads = 0;          ///< 0 = hardware concurrency
};

/// Histograms of one shape: for every descriptor, one soft histogram per sampling.
struct DescriptorSet {
  static constexpr std::uint32_t kVersion = 2;  ///< 2: patches filled, unresolved radii grown
  int bins = 0;
  /// kDescriptorCount × bins each; first and second sampling. compute_descriptors leaves them on
  /// the histogram grid (round_to_histogram_grid).
  Eigen::MatrixXd first, second;
  /// Per radius, the share of base points (both samplings) whose ball the mesh did not resolve
  /// (fewer than kMinPatchVertices vertices: measured on a larger ball). Describes the scan the
  /// set was computed from; not stored with the features.
  std::array<double, kDescriptorRadii.size()> unresolved_share{};
  /// Mean of the two samplings (what distances compare).
  Eigen::MatrixXd mean() const { return 0.5 * (first + second); }
};

/// Descriptors of a shape (scale-invariant: radii and values are relative to the bounding
/// sphere), their histograms on the histogram grid. Error for a mesh that cannot be sampled.
Result<DescriptorSet> compute_descriptors(const Mesh& mesh, const DescriptorOptions& options = {});

/// Measurement error per descriptor and bin: the mean over `training` of |first − second|
/// (kDescriptorCount × bins).
Result<Eigen::MatrixXd> measurement_error(std::span<const DescriptorSet> training);

/// Distance of descriptor `k` between two shapes: Σ_bins max(0, |h_a − h_b| − error_k,bin)
/// over the mean histograms (error may be empty: plain L1).
double descriptor_distance(const DescriptorSet& a, const DescriptorSet& b, int k, const Eigen::MatrixXd& error);
/// descriptor_distance of every descriptor at once (kDescriptorCount), in one pass over the
/// histograms as they lie in memory — what a model compares a pair of shapes with.
Eigen::VectorXd descriptor_distances(const DescriptorSet& a, const DescriptorSet& b, const Eigen::MatrixXd& error);

/// ShapeDNA (Reuter et al. 2006; thesis §3.4.3): the first `count` non-zero eigenvalues of
/// `basis` scaled by area / 4π, so that the sequence is scale-invariant and λ̃ᵢ → i (Weyl's
/// law). Error when the basis holds fewer.
Result<Eigen::VectorXd> shape_dna(const Eigenbasis& basis, double area, int count);

/// Σᵢ |aᵢ − bᵢ| / i over the common length (later eigenvalues are less stable).
double shape_dna_distance(const Eigen::VectorXd& a, const Eigen::VectorXd& b);

/// Versioned binary form ("TSDS", version, bins, histograms, CRC-32) and its validated reader.
std::vector<std::uint8_t> serialize(const DescriptorSet& set);
Result<DescriptorSet> deserialize_descriptor_set(std::span<const std::uint8_t> bytes);

}  // namespace turnstyle
