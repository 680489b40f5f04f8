// `turnstyle info MESH [--json] [--weld TOL]`: the validation report and what repair would do.
#include <iostream>

#include "cli.h"
#include "results_json.h"
#include "turnstyle/io/mesh_io.h"
#include "turnstyle/mesh/normalize.h"
#include "turnstyle/mesh/repair.h"
#include "turnstyle/mesh/validate.h"

namespace turnstyle::cli {

int cmd_info(const std::vector<std::string>& argv) {
  auto args = parse_args(argv, {"--weld"}, {"--json"});
  if (!args.ok()) return usage_error(args.status().message());
  if (args->positional.size() != 1) return usage_error("info takes exactly one MESH (a path or synth:NAME)");
  const std::string& spec = args->positional[0];
  RepairOptions repair_options;
  if (auto w = args->value("--weld")) {
    try {
      repair_options.weld_tolerance = std::stod(*w);
    } catch (...) {
      return usage_error("--weld needs a number");
    }
  }
  auto loaded = load_mesh(spec);
  if (!loaded.ok()) return fail(loaded.status());
  const MeshReport report = validate_mesh(loaded->mesh);
  auto repaired = repair_mesh(loaded->mesh, repair_options);
  const Sphere sphere = repaired.ok() ? bounding_sphere(repaired->mesh) : Sphere{};

  if (args->has("--json")) {
    nlohmann::json j = json::mesh_report(report);
    j = {{"version", 1}, {"path", spec}, {"format", io::format_name(loaded->report.format)}, {"report", j}};
    j["import"] = {{"source_points", loaded->report.source_points}, {"meshes", loaded->report.meshes},
                   {"primitives", loaded->report.primitives},
                   {"polygons_triangulated", loaded->report.polygons_triangulated},
                   {"warnings", loaded->report.warnings}};
    if (repaired.ok()) {
      j["repair"] = json::repair_report(*repaired);
      j["repair"]["bounding_sphere"] = {{"centre", json::vec3(sphere.centre)}, {"radius", sphere.radius}};
    } else {
      j["repair"] = {{"error", repaired.status().to_string()}};
    }
    print_json(j);
    return 0;
  }
  std::cout << spec << " (" << io::format_name(loaded->report.format) << ")\n"
            << "  vertices " << report.num_vertices << ", faces " << report.num_faces << ", edges " << report.num_edges
            << "\n  bounds [" << report.bounds.min.transpose() << "] – [" << report.bounds.max.transpose() << "]\n"
            << "  surface area " << report.surface_area << ", Euler characteristic " << report.euler_characteristic
            << ", boundary loops " << report.boundary_loops << "\n  components " << report.components.size() << ":\n";
  for (std::size_t c = 0; c < report.components.size() && c < 10; ++c) {
    const auto& ci = report.components[c];
    std::cout << "    #" << c << ": " << ci.vertices << " vertices, " << ci.faces << " faces, χ " << ci.euler_characteristic
              << ", boundary loops " << ci.boundary_loops << ", genus "
              << (ci.genus >= 0 ? std::to_string(ci.genus) : std::string("n/a")) << (ci.manifold ? "" : ", non-manifold")
              << (ci.orientable ? "" : ", non-orientable") << '\n';
  }
  if (report.components.size() > 10) std::cout << "    … " << report.components.size() - 10 << " more\n";
  const auto problems = report.problems();
  std::cout << "  problems: " << (problems.empty() ? "none" : "") << '\n';
  for (const auto& p : problems) std::cout << "    " << p << '\n';
  for (const auto& w : loaded->report.warnings) std::cout << "  import warning: " << w << '\n';
  if (repaired.ok()) {
    const auto actions = repaired->report.actions();
    std::cout << "  repair would: " << (actions.empty() ? "change nothing" : "") << '\n';
    for (const auto& a : actions) std::cout << "    " << a << '\n';
    std::cout << "  bounding sphere radius " << sphere.radius << '\n';
  } else {
    std::cout << "  repair fails: " << repaired.status().to_string() << '\n';
  }
  return 0;
}

}  // namespace turnstyle::cli
