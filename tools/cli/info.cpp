// `turnstyle info MESH [--json] [--weld TOL]`: the validation report and what repair would do.
#include <iostream>

#include "cli.h"
#include "turnstyle/io/mesh_io.h"
#include "turnstyle/normalize.h"
#include "turnstyle/repair.h"
#include "turnstyle/validate.h"

namespace turnstyle::cli {
namespace {

nlohmann::json problem_json(const ProblemCount& p) { return {{"count", p.count}, {"examples", p.examples}}; }

nlohmann::json vec_json(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

}  // namespace

nlohmann::json report_json(const MeshReport& r) {
  nlohmann::json comps = nlohmann::json::array();
  for (const auto& c : r.components) {
    comps.push_back({{"vertices", c.vertices}, {"faces", c.faces}, {"edges", c.edges},
                     {"boundary_loops", c.boundary_loops}, {"euler_characteristic", c.euler_characteristic},
                     {"genus", c.genus}, {"manifold", c.manifold}, {"orientable", c.orientable}});
  }
  return {{"vertices", r.num_vertices},
          {"faces", r.num_faces},
          {"edges", r.num_edges},
          {"bounds", {{"min", vec_json(r.bounds.min)}, {"max", vec_json(r.bounds.max)}}},
          {"surface_area", r.surface_area},
          {"boundary_loops", r.boundary_loops},
          {"euler_characteristic", r.euler_characteristic},
          {"components", comps},
          {"clean", r.clean()},
          {"problems",
           {{"nonfinite_vertices", problem_json(r.nonfinite_vertices)},
            {"out_of_range_faces", problem_json(r.out_of_range_faces)},
            {"degenerate_faces", problem_json(r.degenerate_faces)},
            {"duplicate_faces", problem_json(r.duplicate_faces)},
            {"nonmanifold_edges", problem_json(r.nonmanifold_edges)},
            {"nonmanifold_vertices", problem_json(r.nonmanifold_vertices)},
            {"inconsistent_edges", problem_json(r.inconsistent_edges)},
            {"isolated_vertices", problem_json(r.isolated_vertices)}}}};
}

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
    nlohmann::json j = report_json(report);
    j = {{"version", 1}, {"path", spec}, {"format", io::format_name(loaded->report.format)}, {"report", j}};
    j["import"] = {{"source_points", loaded->report.source_points}, {"meshes", loaded->report.meshes},
                   {"primitives", loaded->report.primitives},
                   {"polygons_triangulated", loaded->report.polygons_triangulated},
                   {"warnings", loaded->report.warnings}};
    if (repaired.ok()) {
      j["repair"] = {{"actions", repaired->report.actions()},
                     {"vertices", repaired->mesh.num_vertices()},
                     {"faces", repaired->mesh.num_faces()},
                     {"bounding_sphere", {{"centre", vec_json(sphere.centre)}, {"radius", sphere.radius}}}};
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
