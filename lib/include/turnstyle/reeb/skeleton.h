// Joint/bone skeletons and segmentations from Reeb graphs of the ADF (thesis §5.5): small
// value intervals around the critical points become joints, the rest of the Reeb edges bones;
// joints holding maxima ("improvement" joints) are refined with the Reeb graph of ADF at t/2,
// whose bones inside them are grafted on (§5.5.4); then joint centres, bone polylines and the
// segments of §5.5.5.
#pragma once
#include <cstdint>
#include <vector>
#include <Eigen/Core>
#include "turnstyle/base/status.h"
#include "turnstyle/mesh/mesh.h"
#include "turnstyle/reeb/reeb.h"
#include "turnstyle/spectral/spectral.h"

namespace turnstyle {

struct SkeletonJoint {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  std::vector<std::int32_t> parent_bones, child_bones;  ///< bones arriving from below / leaving upwards
  bool improvement = false;  ///< holds a maximum of the ADF: detail the threshold did not capture
  std::int64_t vertices = 0;
};

struct SkeletonBone {
  std::int32_t start_joint = -1;  ///< the lower end
  std::int32_t end_joint = -1;    ///< the upper end; -1 for a bone ending at a tip (a maximum)
  std::int32_t tip_vertex = -1;   ///< that maximum's vertex, else -1
  std::vector<Eigen::Vector3d> points;  ///< start joint centre, level-set centroids, end centre or tip
  std::int64_t vertices = 0;
  int level = 0;  ///< 0 from the first Reeb graph, k from the graph at t / 2^k (grafted)
};

struct Skeleton {
  std::vector<SkeletonJoint> joints;
  std::vector<SkeletonBone> bones;
  /// Per vertex: its area, a joint (≥ 0: joint id) or a bone (< 0: −1 − bone id).
  std::vector<std::int32_t> vertex_area;
  /// Per vertex: its segment (§5.5.5), 0 … segments − 1.
  std::vector<std::int32_t> vertex_segment;
  int segments = 0;
  double epsilon = 0;  ///< κ μ of the first level
  int levels = 0;      ///< Reeb graphs computed (1 + refinement steps taken)
};

struct SkeletonOptions {
  double t = 0.5;        ///< ADF time of the coarse skeleton
  double kappa = 0.05;   ///< ε = κ μ (§5.5.3)
  int refinements = 2;   ///< at most this many t ← t/2 grafting steps (§5.5.4)
  int bone_samples = 8;  ///< level-set centroids per bone
};

/// μ of §5.5.3, the value ADF_t would take if every eigenfunction were constant:
/// Σ_{i ≥ 0} exp(−t λᵢ/λ₁) / A for M-orthonormal eigenfunctions (constant 1/√A; the thesis's
/// 1/N is the same with unit vertex weights).
Result<double> adf_mean_scale(const Eigenbasis& basis, double t, double area);

/// Joints and bones of one Reeb graph of f (§5.5.3) with threshold ε, and the segmentation of
/// §5.5.5; no refinement.
Result<Skeleton> reeb_joints_and_bones(const Mesh& mesh, const Eigen::VectorXd& f, const ReebGraph& graph, double epsilon,
                                       int bone_samples = 8);

/// The full §5.5 skeleton and segmentation: ADF_t, its Reeb graph and joints/bones, refined
/// at t/2, t/4, ... while improvement joints remain (at most options.refinements times). The
/// basis must hold every eigenpair ADF needs at the smallest time used (adf_eigenbasis for
/// t / 2^refinements); refinement stops early, not silently short, when it does not.
Result<Skeleton> adf_skeleton(const Mesh& mesh, const Eigenbasis& basis, const SkeletonOptions& options = {});

}  // namespace turnstyle
