// Features of many meshes on all cores: what `train`, `classify`, `library add` and the Python
// module compute for a list of inputs.
#pragma once
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "turnstyle/base/status.h"
#include "turnstyle/io/format.h"
#include "turnstyle/pipeline/processor.h"

namespace turnstyle::io {

/// Features of `count` meshes, `threads` shapes at a time (0 = every core) with one thread
/// inside each shape, so the answer does not depend on `threads`. `load(i)` gives mesh i,
/// `name(i)` the context of its error; `tick()` is called after each shape (from the worker
/// threads). The first failure is returned, with its name. With `verdicts`, each shape's
/// verdict (verdict.h) is written there too, in the same order.
Result<std::vector<ShapeFeatures>> features_of_meshes(std::size_t count, const std::function<Result<ImportedMesh>(std::size_t)>& load,
                                                      const std::function<std::string(std::size_t)>& name, const FeatureOptions& options,
                                                      unsigned threads, const std::function<void()>& tick = {},
                                                      std::vector<FeatureVerdict>* verdicts = nullptr);

}  // namespace turnstyle::io
