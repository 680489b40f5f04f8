#include "turnstyle/pipeline/processor.h"

#include <array>
#include <chrono>

#include "turnstyle/base/parallel.h"
#include "turnstyle/decide/model.h"
#include "turnstyle/decide/model_source.h"
#include "turnstyle/mesh/normalize.h"
#include "turnstyle/mesh/repair.h"
#include "turnstyle/mesh/topology.h"
#include "turnstyle/pipeline/verdict.h"
#include "turnstyle/spectral/diffusion.h"
#include "turnstyle/spectral/laplacian.h"

namespace turnstyle {
namespace {

using Clock = std::chrono::steady_clock;

double elapsed_ms(Clock::time_point since) {
  return std::chrono::duration<double, std::milli>(Clock::now() - since).count();
}

/// Components smaller than this fraction of the largest one's area, or away from it, are
/// debris; the others are parts of the piece (BrutalChess's pawn head is 21 % of its body, its
/// bishop's tip 0.2 %).
constexpr double kMinPartArea = 1e-3;

/// What the verdict needs of the meshes, taken by run_feature_stages: the raw mesh, and where
/// its measures go.
struct VerdictWork {
  const Mesh& raw;
  VerdictMeasures& measures;
};

/// The stages after prepare, on a prepared mesh; fills `result`, and `axis` with the outline's
/// axis when the outline stage ran. The three stages are independent: they run concurrently
/// on up to `o.threads` workers (each stage's timing is its own wall time), and the answer does
/// not depend on the schedule; an error is the first stage's in the order spectral, outline,
/// descriptors. With `verdict`, its measures are taken after the outline, on the outline's
/// worker (timings.verdict).
Status run_feature_stages(const Mesh& mesh, const FeatureOptions& o, ProcessResult& result, std::optional<Outline>* axis = nullptr,
                          const VerdictWork* verdict = nullptr) {
  auto spectral = [&]() -> Status {
    if (!o.spectral) return Status();
    // One zero eigenvalue per connected part (a CAD piece's separate head or cross): the
    // ShapeDNA's non-zero eigenvalues come after all of them.
    const int parts = std::max(1, vertex_components(mesh.num_vertices(), mesh.triangles).count);
    EigenOptions eo;
    eo.k = std::min<int>(o.shape_dna_count + parts, static_cast<int>(mesh.num_vertices()) - 1);
    eo.threads = o.threads;
    // L and M once: the eigenpairs and the ADF signature's vertex areas both need M.
    TS_ASSIGN_OR_RETURN(const CotanLaplacian L, cotan_laplacian(mesh));
    TS_ASSIGN_OR_RETURN(const SparseMatrix M, mass_matrix(mesh));
    TS_ASSIGN_OR_RETURN(Eigenbasis basis, laplace_eigenpairs(L.L, M, eo));
    TS_ASSIGN_OR_RETURN(Eigen::VectorXd dna, shape_dna(basis, surface_area(mesh), o.shape_dna_count));
    result.features.shape_dna = std::move(dna);
    TS_ASSIGN_OR_RETURN(Eigen::VectorXd adf, adf_signature(basis, M.diagonal()));
    result.features.adf_signature = std::move(adf);
    result.eigenbasis = std::make_shared<const Eigenbasis>(std::move(basis));
    return Status();
  };
  auto outline_stage = [&]() -> Status {
    if (!o.outline) return Status();
    OutlineOptions oo;
    oo.samples = o.outline_samples;
    TS_ASSIGN_OR_RETURN(Outline out, outline(mesh, oo));
    result.features.symmetry_score = out.axis.symmetry_score;
    if (axis != nullptr) *axis = out;
    result.features.outline = std::move(out.curve);
    return Status();
  };
  auto verdict_stage = [&]() -> Status {
    if (verdict == nullptr) return Status();
    verdict->measures = verdict_measures(verdict->raw, mesh, axis != nullptr && axis->has_value() ? &**axis : nullptr);
    return Status();
  };
  auto describe = [&]() -> Status {
    if (!o.descriptors) return Status();
    DescriptorOptions d;
    d.base_points = o.descriptor_base_points;
    d.bins = o.descriptor_bins;
    d.seed = o.seed;
    d.threads = o.threads;
    TS_ASSIGN_OR_RETURN(DescriptorSet set, compute_descriptors(mesh, d));
    result.features.descriptors = std::move(set);
    return Status();
  };
  // A stage's wall time, kept also when it fails.
  auto timed = [](double& ms, const auto& stage) {
    const auto start = Clock::now();
    Status s = stage();
    ms = elapsed_ms(start);
    return s;
  };
  // Each stage's status kept apart: the error is the stage's own, without a task index.
  std::array<Status, 3> status;
  TS_RETURN_IF_ERROR(parallel_for(status.size(), o.threads, [&](std::size_t stage) {
    if (stage == 0) {
      status[stage] = timed(result.timings.spectral, spectral);
    } else if (stage == 1) {
      status[stage] = timed(result.timings.outline, outline_stage);
      if (status[stage].ok()) status[stage] = timed(result.timings.verdict, verdict_stage);
    } else {
      status[stage] = timed(result.timings.describe, describe);
    }
    return Status();
  }));
  for (const Status& s : status) TS_RETURN_IF_ERROR(s);
  return Status();
}

}  // namespace

Result<Mesh> prepare_mesh(const Mesh& mesh, std::vector<std::string>* actions) {
  RepairOptions ro;
  ro.weld_tolerance = 1e-9 * bounding_box(mesh).diagonal();
  ro.min_component_area = kMinPartArea;
  ro.drop_detached_components = true;
  TS_ASSIGN_OR_RETURN(RepairedMesh repaired, repair_mesh(mesh, ro));
  if (actions != nullptr) *actions = repaired.report.actions();
  TS_ASSIGN_OR_RETURN(NormalizedMesh normalized, normalize_mesh(repaired.mesh, ScaleMode::kUnitRadius));
  return std::move(normalized.mesh);
}

Processor::Processor(FeatureOptions options) : options_(options) {}

Processor::Processor(std::shared_ptr<const Model> model)
    : Processor(model ? std::make_shared<const HeldModel>(std::move(model)) : std::shared_ptr<const ModelSource>()) {}

Processor::Processor(std::shared_ptr<const ModelSource> source) : source_(std::move(source)) {
  if (source_) options_ = source_->metric().features;
}

Result<ShapeFeatures> Processor::features(const Mesh& mesh) const {
  TS_ASSIGN_OR_RETURN(Mesh prepared, prepare_mesh(mesh));
  ProcessResult result;
  TS_RETURN_IF_ERROR(run_feature_stages(prepared, options_, result));
  return std::move(result.features);
}

Result<ProcessResult> Processor::process(const Mesh& mesh) const {
  ProcessResult result;
  auto start = Clock::now();
  TS_ASSIGN_OR_RETURN(Mesh prepared, prepare_mesh(mesh, &result.repairs));
  result.vertices = static_cast<std::int64_t>(prepared.num_vertices());
  result.faces = static_cast<std::int64_t>(prepared.num_faces());
  result.timings.prepare = elapsed_ms(start);
  std::optional<Outline> outline;
  VerdictMeasures measures;
  const VerdictWork verdict{mesh, measures};
  TS_RETURN_IF_ERROR(run_feature_stages(prepared, options_, result, &outline, &verdict));
  start = Clock::now();
  result.verdict = feature_verdict(measures, outline ? &*outline : nullptr, result.features.descriptors ? &*result.features.descriptors : nullptr);
  result.timings.verdict += elapsed_ms(start);
  if (source_) {
    start = Clock::now();
    TS_ASSIGN_OR_RETURN(result.model, source_->model_for(std::span<const ShapeFeatures>(&result.features, 1), ModelUse::kClassify));
    TS_ASSIGN_OR_RETURN(Classification c, classify(*result.model, result.features));
    result.classification = std::make_shared<const Classification>(std::move(c));
    result.timings.decide = elapsed_ms(start);
  }
  return result;
}

}  // namespace turnstyle
