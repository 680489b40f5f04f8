// The verdict on one scan's features (issue 37): can its outline and its descriptors be
// trusted, and what did preparing the mesh do to it — welded parts, inner parts the outline
// ignores, low rotational symmetry, radii the mesh does not resolve.
#pragma once
#include <cstdint>
#include <vector>

#include "turnstyle/mesh/mesh.h"
#include "turnstyle/shape/descriptors.h"
#include "turnstyle/shape/features.h"
#include "turnstyle/shape/outline.h"

namespace turnstyle {

struct VerdictOptions {
  /// Below this rotational symmetry score the outline is doubtful: the piece is not a solid of
  /// revolution (a knight, a tooth), or its axis was not found.
  double min_symmetry = 0.5;
  /// Above this share of base points whose ball the mesh does not resolve, at any radius, the
  /// descriptors are doubtful (a coarse mesh measured on larger balls than asked).
  double max_unresolved_share = 0.5;
  /// How far inside the outline (unit height) surface must lie to count as unseen by it.
  double outline_tolerance = 0.015;
  /// Surface inside the outline above this share of the area gets a note.
  double inner_area_share = 0.15;
};

/// The verdict on a scan: `raw` as it came, `prepared` as the Processor analysed it, its
/// outline (with the axis, when computed) and descriptors (when computed). Notes: welding that
/// joined components, surface inside the outline (area_inside_outline, above
/// `inner_area_share`), a low symmetry score (the outline doubtful), the radii from 0.04 up
/// that most balls do not resolve (the descriptors doubtful when 0.04 is one of them: they then
/// rest on two scales). The radius 0.01 is not reported: meshes under ~10⁵ vertices seldom
/// resolve it, and its balls grow to what they do (descriptors.h). A raw mesh with indices out
/// of range counts only its valid faces' components.
FeatureVerdict feature_verdict(const Mesh& raw, const Mesh& prepared, const Outline* outline, const DescriptorSet* descriptors,
                               const VerdictOptions& options = {});

/// What the verdict measures on the meshes themselves. The Processor takes them on the
/// outline's worker, beside the descriptors, then judges them with the features.
struct VerdictMeasures {
  std::int32_t components_as_it_came = 0;  ///< of the raw mesh (its faces with indices in range)
  std::int32_t components_welded = 0;      ///< of the prepared mesh
  double inner_area_share = 0.0;           ///< area_inside_outline; 0 without an outline
};
/// The measures of `raw`, `prepared` and `outline` (null: none) under `options`.
VerdictMeasures verdict_measures(const Mesh& raw, const Mesh& prepared, const Outline* outline, const VerdictOptions& options = {});
/// feature_verdict from measures already taken.
FeatureVerdict feature_verdict(const VerdictMeasures& measures, const Outline* outline, const DescriptorSet* descriptors,
                               const VerdictOptions& options = {});

/// The share of `mesh`'s surface area that lies inside `outline`, farther than `tolerance`
/// (unit height) from it: an inner wall of a hollow shell, a part hidden inside another, a
/// cavity such as a rook's well — surface the outline does not see (outline_curve traces the
/// outer boundary). By face centroids in the (height, radius) half-plane of the outline's axis;
/// 0 for a mesh check_mesh refuses or an outline without a finite curve and a height.
double area_inside_outline(const Mesh& mesh, const Outline& outline, double tolerance);

}  // namespace turnstyle
