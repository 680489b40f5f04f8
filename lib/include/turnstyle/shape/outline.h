// Rotational symmetry axis and outline curve of a scanned piece (thesis §7.5.1): the profile
// of the object in the (radius, height) half-plane, from the bottom axis point to the top
// axis point, scaled to unit height.
#pragma once

#include <Eigen/Core>

#include "turnstyle/mesh/mesh.h"
#include "turnstyle/shape/curves.h"

namespace turnstyle {

struct SymmetryAxis {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();      ///< the axis point at the base (height 0)
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();  ///< unit, from base to top
  double height = 0.0;                                   ///< extent of the mesh along the axis
  /// 1 for a surface of revolution, → 0 as the cross-sections stop being circles. From the
  /// spread of the largest radius over 24 angular sectors in each of 24 height slices:
  /// a = median over slices of std/mean, score = exp(−(a / 0.05)²).
  double symmetry_score = 0.0;
  int refinement_iterations = 0;
};

struct AxisOptions {
  int max_iterations = 10;              ///< reweighting rounds of the line-complex fit
  std::int64_t score_samples = 20000;   ///< surface samples for the symmetry score
  std::uint64_t seed = 1;
};

/// The symmetry axis. Initial estimate: the area-weighted PCA axis whose variance is most
/// isolated from the other two, through the centroid. Refinement: the normals of a surface of
/// revolution meet its axis, so (d, m) minimizing Σ w (d·(n × p) − m·n)² over face centroids
/// p and normals n (a linear line complex, Pottmann & Randrup 1998) with Tukey weights on the
/// out-of-meridian angle, iterated. Orientation: the end whose faces are flat (normal along
/// the axis) and wide — Σ area·radius·|n·d|⁴ over the last 10 % of height — is the base.
Result<SymmetryAxis> symmetry_axis(const Mesh& mesh, const AxisOptions& options = {});

struct OutlineOptions {
  int samples = 256;       ///< points of the returned curve, evenly spaced by arc length
  int raster = 1024;       ///< pixels along the height; the radius axis gets square pixels
  double smoothing = 1.5;  ///< Gaussian smoothing of the traced boundary, in pixels
  AxisOptions axis;
};

struct Outline {
  SymmetryAxis axis;
  /// samples by 2: (radius, height), height from 0 (bottom axis point) to 1 (top axis point),
  /// radius in the same unit.
  Curve curve;
};

/// Outline of `mesh` around `axis`: every triangle is mapped to the (height, radius)
/// half-plane and rasterized conservatively — split until its image is its vertices' images'
/// triangle within half a pixel, since the radius is not linear across a triangle (a cap fanned
/// from its rim reaches the axis though no vertex does: low-poly and flat-shaded pieces, and
/// pieces of separate parts, keep their silhouette); the axis segment and the two end columns
/// (which close a missing base) are added; the outer boundary of that union is traced (Moore
/// neighbourhood) from the bottom axis point to the top one, so overhangs such as collars
/// are kept; smoothed, resampled by arc length and scaled to unit height.
Result<Curve> outline_curve(const Mesh& mesh, const SymmetryAxis& axis, const OutlineOptions& options = {});

/// An outline (radius, height) scaled so that its widest radius is 1 — the piece's height then
/// says how tall it stands against its own width: what the second outline metric compares
/// (model.h, OutlineMetrics). Error for a curve without a positive finite radius.
Result<Curve> unit_width_curve(const Curve& outline);

/// symmetry_axis followed by outline_curve.
Result<Outline> outline(const Mesh& mesh, const OutlineOptions& options = {});

}  // namespace turnstyle
