#include "turnstyle/io/mesh_features.h"

#include "turnstyle/base/parallel.h"

namespace turnstyle::io {

Result<std::vector<ShapeFeatures>> features_of_meshes(std::size_t count, const std::function<Result<ImportedMesh>(std::size_t)>& load,
                                                      const std::function<std::string(std::size_t)>& name, const FeatureOptions& options,
                                                      unsigned threads, const std::function<void()>& tick,
                                                      std::vector<FeatureVerdict>* verdicts) {
  FeatureOptions per_shape = options;
  per_shape.threads = 1;  // parallel over shapes instead
  const Processor processor(per_shape);
  std::vector<ShapeFeatures> out(count);
  if (verdicts != nullptr) verdicts->assign(count, FeatureVerdict{});
  TS_RETURN_IF_ERROR(parallel_for(count, threads, [&](std::size_t i) -> Status {
    auto mesh = load(i);
    if (!mesh.ok()) return mesh.status().with_context(name(i));
    if (verdicts != nullptr) {
      auto r = processor.process(mesh->mesh);  // the features and their verdict
      if (!r.ok()) return r.status().with_context(name(i));
      out[i] = std::move(r->features);
      (*verdicts)[i] = std::move(r->verdict);
      if (tick) tick();
      return Status();
    }
    auto f = processor.features(mesh->mesh);
    if (!f.ok()) return f.status().with_context(name(i));
    out[i] = std::move(*f);
    if (tick) tick();
    return Status();
  }));
  return out;
}

}  // namespace turnstyle::io
