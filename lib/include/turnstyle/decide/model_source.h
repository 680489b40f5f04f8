// What scans are classified against and group decisions are made with (issue 39): a model
// held whole, or — for a library too large to hold — a model of the library's shapes near the
// scans, one per call (library_neighbourhood.h). Every model a source gives shares one metric,
// so D_f between two scans (member_distance) does not depend on which model they met.
#pragma once
#include <memory>
#include <span>
#include <utility>

#include "turnstyle/base/status.h"
#include "turnstyle/decide/model.h"

namespace turnstyle {

/// What a model is asked for, and so which shapes it must hold.
enum class ModelUse {
  kClassify,  ///< each scan on its own (§7.2.1): the shapes nearest to it
  kGroup,     ///< a group's single-step sort and replacements (§7.2.2, §7.3.2): whole styles
  kPairwise,  ///< also D_f between the model's shapes: multi-step sorting, a batch sort
};

class ModelSource {
 public:
  virtual ~ModelSource() = default;
  /// The metric every model given shares: feature options, metric names, weights, label
  /// metric and the label names it knows (its shapes may be absent).
  virtual const Model& metric() const = 0;
  /// A model holding the shapes `scans` are to be compared with for `use`. Thread-safe.
  virtual Result<std::shared_ptr<const Model>> model_for(std::span<const ShapeFeatures> scans, ModelUse use) const = 0;
};

/// A model held whole: every call gives that model.
class HeldModel final : public ModelSource {
 public:
  explicit HeldModel(std::shared_ptr<const Model> model) : model_(std::move(model)) {}
  const Model& metric() const override { return *model_; }
  Result<std::shared_ptr<const Model>> model_for(std::span<const ShapeFeatures>, ModelUse) const override { return model_; }

 private:
  std::shared_ptr<const Model> model_;
};

}  // namespace turnstyle
