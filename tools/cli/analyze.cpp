// `turnstyle analyze MESH --outline [--json] [--samples N]`: symmetry axis, rotational
// symmetry score and outline curve. (Spectral and Reeb analyses join this command later.)
#include <iostream>

#include "cli.h"
#include "turnstyle/outline.h"
#include "turnstyle/repair.h"

namespace turnstyle::cli {

namespace {
nlohmann::json vec_json(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }
}  // namespace

Result<Outline> outline_of(const std::string& spec, int samples) {
  TS_ASSIGN_OR_RETURN(auto loaded, load_mesh(spec));
  RepairOptions ro;
  ro.weld_tolerance = 1e-9 * bounding_box(loaded.mesh).diagonal();
  TS_ASSIGN_OR_RETURN(auto repaired, repair_mesh(loaded.mesh, ro));
  OutlineOptions oo;
  oo.samples = samples;
  auto o = outline(repaired.mesh, oo);
  if (!o.ok()) return o.status().with_context(spec);
  return o;
}

int cmd_analyze(const std::vector<std::string>& argv) {
  auto args = parse_args(argv, {"--samples"}, {"--json", "--outline"});
  if (!args.ok()) return usage_error(args.status().message());
  if (args->positional.size() != 1) return usage_error("analyze takes exactly one MESH");
  if (!args->has("--outline")) return usage_error("analyze needs an analysis to run: --outline");
  int samples = 256;
  if (auto s = args->value("--samples")) {
    try {
      samples = std::stoi(*s);
    } catch (...) {
      return usage_error("--samples needs an integer");
    }
  }
  auto o = outline_of(args->positional[0], samples);
  if (!o.ok()) return fail(o.status());
  if (args->has("--json")) {
    nlohmann::json curve = nlohmann::json::array();
    for (Eigen::Index i = 0; i < o->curve.rows(); ++i) curve.push_back({o->curve(i, 0), o->curve(i, 1)});
    print_json({{"version", 1},
                {"path", args->positional[0]},
                {"outline",
                 {{"axis", {{"point", vec_json(o->axis.point)}, {"direction", vec_json(o->axis.direction)}}},
                  {"height", o->axis.height},
                  {"symmetry_score", o->axis.symmetry_score},
                  {"curve", curve}}}});
    return 0;
  }
  std::cout << args->positional[0] << "\n  axis point [" << o->axis.point.transpose() << "], direction ["
            << o->axis.direction.transpose() << "]\n  height " << o->axis.height << ", rotational symmetry score "
            << o->axis.symmetry_score << "\n  outline: " << o->curve.rows() << " points, length "
            << curve_length(o->curve) << " (unit height)\n";
  return 0;
}

}  // namespace turnstyle::cli
