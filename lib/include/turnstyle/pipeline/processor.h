// The on-the-fly pipeline of one scan (docs/DESIGN.md "Data flow"): prepare → spectral →
// outline → describe → decide. A Processor is configured once (stages, parameters, an
// optional Model) and is then a pure function of the mesh: process() holds no mutable state,
// so one Processor serves concurrent scans. Within one call the eigenbasis and the samples
// are computed once and reused by every later stage.
#pragma once
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>
#include <Eigen/Core>
#include "turnstyle/base/status.h"
#include "turnstyle/mesh/mesh.h"
#include "turnstyle/shape/features.h"
#include "turnstyle/shape/outline.h"
#include "turnstyle/spectral/spectral.h"

namespace turnstyle {

struct Model;
struct Classification;
class ModelSource;

/// Wall time of each stage of one process() call, milliseconds. Spectral, outline and describe
/// run concurrently when the options allow threads, so their sum exceeds the call's wall time.
struct StageTimings {
  double prepare = 0, spectral = 0, outline = 0, describe = 0, verdict = 0, decide = 0;
  /// The stages' times added up (the call's wall time when they ran one after another).
  double total() const { return prepare + spectral + outline + describe + verdict + decide; }
};

/// The result of one scan.
struct ProcessResult {
  std::int64_t vertices = 0, faces = 0;  ///< after preparation
  std::vector<std::string> repairs;      ///< what the prepare stage changed
  ShapeFeatures features;
  FeatureVerdict verdict;                ///< whether the outline and descriptors can be trusted (verdict.h)
  std::shared_ptr<const Eigenbasis> eigenbasis;  ///< when the spectral stage ran
  std::shared_ptr<const Classification> classification;  ///< when a model is loaded
  std::shared_ptr<const Model> model;  ///< what `classification` refers to (its shapes and names)
  StageTimings timings;
};

/// Prepare stage: welds (tolerance 1e-9 of the bounding-box diagonal), drops invalid,
/// degenerate and duplicate faces, orients, drops scan debris — components under 0.1 % of the
/// largest one's area or outside its bounding box (see RepairOptions) — while the separate
/// parts of a multi-part model stay, and drops unreferenced vertices. Error for a mesh with
/// nothing usable left.
Result<Mesh> prepare_mesh(const Mesh& mesh, std::vector<std::string>* actions = nullptr);

class Processor {
 public:
  /// A processor computing `options`' features; with a model (or a source of models,
  /// model_source.h), its feature options are used instead and every scan is classified
  /// against it (against the model the source gives for that scan).
  explicit Processor(FeatureOptions options = {});
  explicit Processor(std::shared_ptr<const Model> model);
  explicit Processor(std::shared_ptr<const ModelSource> source);

  const FeatureOptions& options() const { return options_; }
  /// What scans are classified against; nullptr without a model.
  const std::shared_ptr<const ModelSource>& source() const { return source_; }

  /// Features of one mesh (prepare, spectral, outline, describe). Thread-safe.
  Result<ShapeFeatures> features(const Mesh& mesh) const;
  /// All stages, with decide when a model is loaded. Thread-safe.
  Result<ProcessResult> process(const Mesh& mesh) const;

 private:
  FeatureOptions options_;
  std::shared_ptr<const ModelSource> source_;
};

}  // namespace turnstyle
