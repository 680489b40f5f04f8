// `turnstyle demo`: the main job on built-in data. At this stage of the project: every
// built-in shape is posed, noised and encoded as a Draco GLB (what the scanner sends),
// decoded by the bounded reader, validated, repaired and normalized, with timings.
#include <chrono>
#include <cstdio>
#include <iostream>

#include "cli.h"
#include "turnstyle/io/gltf.h"
#include "turnstyle/io/mesh_io.h"
#include "turnstyle/normalize.h"
#include "turnstyle/outline.h"
#include "turnstyle/repair.h"
#include "turnstyle/synthetic.h"
#include "turnstyle/validate.h"

namespace turnstyle::cli {

int cmd_demo(const std::vector<std::string>& argv) {
  auto args = parse_args(argv, {}, {"--quiet"});
  if (!args.ok()) return usage_error(args.status().message());
  if (!args->positional.empty()) return usage_error("demo takes no positional arguments");
  const bool quiet = args->has("--quiet");
  const auto names = synthetic_names();
  std::printf("%-10s %9s %8s %8s %5s %6s %9s %9s  %s\n", "shape", "GLB bytes", "vertices", "faces", "genus", "comps",
              "decode ms", "symmetry", "problems / repair");
  std::uint64_t seed = 11;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (!quiet) std::fprintf(stderr, "[%zu/%zu] %s\n", i + 1, names.size(), names[i].c_str());
    auto m = load_mesh("synth:" + names[i]);
    if (!m.ok()) return fail(m.status());
    Mesh scan = synth::transform_mesh(m->mesh, synth::random_similarity(seed++, 5.0, 0.5, 3.0));
    io::WriteOptions wo;
    wo.draco = true;
    auto payload = io::encode_glb(scan, wo);
    if (!payload.ok()) return fail(payload.status().with_context(names[i]));
    const auto t0 = std::chrono::steady_clock::now();
    auto decoded = io::decode_mesh(*payload);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (!decoded.ok()) return fail(decoded.status().with_context(names[i]));
    const MeshReport report = validate_mesh(decoded->mesh);
    RepairOptions ro;
    ro.weld_tolerance = 1e-9 * report.bounds.diagonal();
    auto repaired = repair_mesh(decoded->mesh, ro);
    if (!repaired.ok()) return fail(repaired.status().with_context(names[i]));
    auto normalized = normalize_mesh(repaired->mesh, ScaleMode::kUnitArea);
    if (!normalized.ok()) return fail(normalized.status().with_context(names[i]));
    const MeshReport after = validate_mesh(normalized->mesh);
    std::string notes;
    for (const auto& p : report.problems()) notes += (notes.empty() ? "" : "; ") + p;
    for (const auto& a : repaired->report.actions()) notes += (notes.empty() ? "" : "; ") + a;
    const std::string genus = after.components.size() == 1 && after.components[0].genus >= 0
                                  ? std::to_string(after.components[0].genus)
                                  : "-";
    // Rotational symmetry: the score that decides whether an outline curve describes the piece.
    const auto axis = symmetry_axis(normalized->mesh);
    const std::string symmetry = axis.ok() ? std::to_string(axis->symmetry_score).substr(0, 5) : "-";
    std::printf("%-10s %9zu %8lld %8lld %5s %6zu %9.1f %9s  %s\n", names[i].c_str(), payload->size(),
                static_cast<long long>(after.num_vertices), static_cast<long long>(after.num_faces), genus.c_str(),
                after.components.size(), ms, symmetry.c_str(), notes.empty() ? "clean" : notes.c_str());
  }
  return 0;
}

}  // namespace turnstyle::cli
