// `turnstyle analyze MESH [--outline] [--eigen K] [--adf T [--gltf-out FILE]] [--float32] [--json]`:
// symmetry axis and outline curve; Laplace–Beltrami eigenvalues with timings; ADF statistics
// and an ADF-coloured GLB.
#include <chrono>
#include <cmath>
#include <iostream>
#include <sstream>
#include <stdexcept>

#include "cli.h"
#include "results_json.h"
#include "turnstyle/diffusion.h"
#include "turnstyle/io/gltf.h"
#include "turnstyle/io/mesh_io.h"
#include "turnstyle/outline.h"
#include "turnstyle/evolution.h"
#include "turnstyle/reeb.h"
#include "turnstyle/skeleton.h"
#include "turnstyle/repair.h"

namespace turnstyle::cli {

/// A mesh from a path or synth:NAME, welded and repaired (what every analysis starts from).
Result<Mesh> prepared_mesh(const std::string& spec) {
  TS_ASSIGN_OR_RETURN(auto loaded, load_mesh(spec));
  RepairOptions ro;
  ro.weld_tolerance = 1e-9 * bounding_box(loaded.mesh).diagonal();
  ro.keep_largest_component = false;
  TS_ASSIGN_OR_RETURN(auto repaired, repair_mesh(loaded.mesh, ro));
  return std::move(repaired.mesh);
}

Result<Outline> outline_of(const std::string& spec, int samples) {
  TS_ASSIGN_OR_RETURN(Mesh mesh, prepared_mesh(spec));
  OutlineOptions oo;
  oo.samples = samples;
  auto o = outline(mesh, oo);
  if (!o.ok()) return o.status().with_context(spec);
  return o;
}

namespace {

/// Blue → red colour ramp of values normalized to [0, 1].
Eigen::Matrix<float, Eigen::Dynamic, 3> ramp(const Eigen::VectorXd& v) {
  const double lo = v.minCoeff(), hi = v.maxCoeff();
  Eigen::Matrix<float, Eigen::Dynamic, 3> c(v.size(), 3);
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    const double t = hi > lo ? (v(i) - lo) / (hi - lo) : 0.5;
    c.row(i) << static_cast<float>(t), static_cast<float>(0.3 + 0.4 * (1 - std::abs(2 * t - 1))), static_cast<float>(1 - t);
  }
  return c;
}

double parse_number(const std::string& s, const char* flag) {
  try {
    std::size_t used = 0;
    const double v = std::stod(s, &used);
    if (used == s.size()) return v;
  } catch (...) {
  }
  throw std::invalid_argument(std::string(flag) + " needs a number");
}

/// Distinct colours for segment ids (golden-ratio hues).
Eigen::Matrix<float, Eigen::Dynamic, 3> segment_colors(const std::vector<std::int32_t>& segment) {
  Eigen::Matrix<float, Eigen::Dynamic, 3> c(static_cast<Eigen::Index>(segment.size()), 3);
  for (std::size_t i = 0; i < segment.size(); ++i) {
    const double h = std::fmod(0.618033988749895 * (segment[i] + 1), 1.0) * 6.0;
    const double x = 1.0 - std::abs(std::fmod(h, 2.0) - 1.0);
    const double rgb[6][3] = {{1, x, 0}, {x, 1, 0}, {0, 1, x}, {0, x, 1}, {x, 0, 1}, {1, 0, x}};
    const auto* p = rgb[static_cast<int>(h) % 6];
    c.row(static_cast<Eigen::Index>(i)) << static_cast<float>(0.2 + 0.7 * p[0]), static_cast<float>(0.2 + 0.7 * p[1]), static_cast<float>(0.2 + 0.7 * p[2]);
  }
  return c;
}

}  // namespace

int cmd_analyze(const std::vector<std::string>& argv) {
  auto args = parse_args(argv, {"--samples", "--eigen", "--adf", "--t", "--gltf-out", "--refine", "--t-start"},
                         {"--json", "--outline", "--reeb", "--salient", "--float32"});
  if (!args.ok()) return usage_error(args.status().message());
  if (args->positional.size() != 1) return usage_error("analyze takes exactly one MESH");
  const std::string& spec = args->positional[0];
  if (!args->has("--outline") && !args->has("--eigen") && !args->has("--adf") && !args->has("--reeb") && !args->has("--salient")) {
    return usage_error("analyze needs an analysis: --outline, --eigen K, --adf T, --reeb [--t T] or --salient");
  }
  const auto samples_flag = count_flag(*args, "--samples", 2, kMaxOutlineSamples, 256);
  if (!samples_flag.ok()) return usage_error(samples_flag.status().message());
  const int samples = static_cast<int>(*samples_flag);
  int k = 0;  // k < 1 with --eigen is refused by the solver
  double t = 0.5;
  try {
    if (auto s = args->value("--eigen")) k = static_cast<int>(parse_number(*s, "--eigen"));
    if (auto s = args->value("--adf")) t = parse_number(*s, "--adf");
    if (auto s = args->value("--t")) t = parse_number(*s, "--t");
  } catch (const std::invalid_argument& e) {
    return usage_error(e.what());
  }
  if (args->has("--gltf-out") && !args->has("--adf") && !args->has("--reeb")) return usage_error("--gltf-out goes with --adf T or --reeb");
  nlohmann::json j = {{"version", 1}, {"path", spec}};
  std::ostringstream text;
  if (args->has("--outline")) {
    auto o = outline_of(spec, samples);
    if (!o.ok()) return fail(o.status());
    j["outline"] = json::outline(*o);
    text << "  axis point [" << o->axis.point.transpose() << "], direction [" << o->axis.direction.transpose()
         << "]\n  height " << o->axis.height << ", rotational symmetry score " << o->axis.symmetry_score
         << "\n  outline: " << o->curve.rows() << " points, length " << curve_length(o->curve) << " (unit height)\n";
  }
  if (args->has("--salient")) {
    // Chapter 6: the normalized ADF's Reeb graphs from t_start ×1.1 to 10, tracked.
    auto mesh = prepared_mesh(spec);
    if (!mesh.ok()) return fail(mesh.status());
    EvolutionOptions eo;
    try {
      eo.t_start = std::stod(args->value("--t-start").value_or("0.01"));
    } catch (...) {
      return usage_error("--t-start takes a number");
    }
    if (!(eo.t_start > 0 && eo.t_start <= eo.t_end)) return usage_error("--t-start takes a time in (0, 10]");
    const auto t0 = std::chrono::steady_clock::now();
    auto L = cotan_laplacian(*mesh);
    if (!L.ok()) return fail(L.status());
    auto M = mass_matrix(*mesh);
    if (!M.ok()) return fail(M.status());
    auto b = adf_eigenbasis(L->L, *M, eo.t_start);
    if (!b.ok()) {
      return fail(b.status().with_context(spec + ": the ADF at t = " + args->value("--t-start").value_or("0.01") +
                                          " needs more of the spectrum than this mesh has; a coarse mesh needs a larger --t-start"));
    }
    auto ev = track_reeb_evolution(*mesh, *b, eo);
    if (!ev.ok()) return fail(ev.status().with_context(spec));
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const std::vector<std::int32_t> salient = salient_regions(*ev);
    nlohmann::json regions = nlohmann::json::array();
    for (std::int32_t i : salient) {
      const EvolvingEdge& e = ev->tracks[static_cast<std::size_t>(i)];
      regions.push_back({{"best_scale", e.best_sample}, {"best_t", ev->times[static_cast<std::size_t>(e.best_sample)]},
                         {"total_edge_length", e.total_edge_length}, {"lifespan_decades", ev->lifespan(e)},
                         {"t_birth", ev->times[static_cast<std::size_t>(e.first_sample)]}, {"t_death", ev->times[static_cast<std::size_t>(e.last_sample)]},
                         {"vertices", e.best_region.size()}});
    }
    int intermediate = 0;
    for (int x : ev->intermediate) intermediate += x;
    j["salient"] = {{"samples", ev->times.size()}, {"t_start", eo.t_start}, {"tracks", ev->tracks.size()}, {"intermediate_graphs", intermediate},
                    {"eigenpairs", b->size()}, {"theta", 0.5}, {"sigma", 0.01}, {"regions", regions}, {"seconds", seconds}};
    text << "  " << ev->times.size() << " scales from t = " << eo.t_start << " (" << b->size() << " eigenpairs), " << ev->tracks.size()
         << " evolving Reeb edges, " << salient.size() << " salient regions (θ = 1/2, σ = 0.01; " << seconds << " s):\n";
    for (std::size_t r = 0; r < std::min<std::size_t>(salient.size(), 10); ++r) {
      const EvolvingEdge& e = ev->tracks[static_cast<std::size_t>(salient[r])];
      text << "    best scale " << e.best_sample << " (t = " << ev->times[static_cast<std::size_t>(e.best_sample)] << "), total edge length "
           << e.total_edge_length << ", lifespan " << ev->lifespan(e) << " decades, " << e.best_region.size() << " vertices\n";
    }
  }
  if (args->has("--eigen") || args->has("--adf") || args->has("--reeb")) {
    auto mesh = prepared_mesh(spec);
    if (!mesh.ok()) return fail(mesh.status());
    const auto t0 = std::chrono::steady_clock::now();
    auto L = cotan_laplacian(*mesh);
    if (!L.ok()) return fail(L.status());
    auto M = mass_matrix(*mesh);
    if (!M.ok()) return fail(M.status());
    const double build_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    // --float32: eigenvectors stored in single precision (half the memory, EigenOptions::float_vectors).
    EigenOptions eo;
    eo.float_vectors = args->has("--float32");
    const char* precision = eo.float_vectors ? "float32" : "double";
    if (args->has("--eigen")) {
      eo.k = k;
      auto b = laplace_eigenpairs(L->L, *M, eo);
      if (!b.ok()) return fail(b.status().with_context(spec));
      j["eigen"] = {{"k", k}, {"eigenvalues", std::vector<double>(b->values.data(), b->values.data() + b->values.size())},
                    {"zero_modes", b->zero_modes}, {"clamped_cotangents", L->clamped_cotangents},
                    {"timings", {{"operators_s", build_s}, {"solve_s", b->stats.seconds}}},
                    {"windows", b->stats.windows}, {"factorizations", b->stats.factorizations}, {"solves", b->stats.solves},
                    {"vectors", precision}};
      text << "  " << k << " eigenpairs in " << b->stats.seconds << " s (operators " << build_s << " s, " << b->stats.windows
           << " window(s), " << b->stats.solves << " solves); zero modes " << b->zero_modes << "\n  λ:";
      for (Eigen::Index i = 0; i < std::min<Eigen::Index>(b->values.size(), 12); ++i) text << ' ' << b->values(i);
      text << (b->values.size() > 12 ? " …" : "") << '\n';
    }
    if (args->has("--adf") || args->has("--reeb")) {
      // --reeb refines its skeleton at t/2, t/4, ... (§5.5.4): the basis must reach the finest.
      const int refine = args->has("--reeb") ? std::stoi(args->value("--refine").value_or("1")) : 0;
      if (refine < 0 || refine > 4) return usage_error("--refine takes 0 … 4");
      auto b = adf_eigenbasis(L->L, *M, t / std::pow(2.0, refine), kAdfDelta, eo);
      if (!b.ok()) return fail(b.status().with_context(spec));
      auto adf = auto_diffusion(*b, t);
      if (!adf.ok()) return fail(adf.status());
      j["adf"] = {{"t", t}, {"eigenpairs", b->size()}, {"min", adf->minCoeff()}, {"max", adf->maxCoeff()},
                  {"mean", M->diagonal().dot(*adf) / M->diagonal().sum()}, {"vectors", precision}};
      text << "  ADF at t = " << t << " from " << b->size() << " eigenpairs: min " << adf->minCoeff() << ", max " << adf->maxCoeff() << '\n';
      io::GlbOverlay overlay;
      overlay.vertex_colors = ramp(*adf);
      if (args->has("--reeb")) {
        const auto r0 = std::chrono::steady_clock::now();
        auto g = reeb_graph(*mesh, *adf);
        if (!g.ok()) return fail(g.status().with_context(spec));
        const ReebSkeleton skeleton = reeb_skeleton(*mesh, *adf, *g);
        const double reeb_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - r0).count();
        j["reeb"] = json::reeb(*g, skeleton);
        j["reeb"]["function"] = "adf";
        j["reeb"]["t"] = t;
        j["reeb"]["seconds"] = reeb_s;
        text << "  Reeb graph of the ADF: " << g->nodes.size() << " nodes, " << g->edges.size() << " edges, " << g->loops() << " loop(s); "
             << g->critical.sources << " sources, " << g->critical.sinks << " sinks, " << g->critical.saddles << " saddles ("
             << reeb_s << " s)\n";
        SkeletonOptions so;
        so.t = t;
        so.refinements = refine;
        auto bones = adf_skeleton(*mesh, *b, so);
        if (!bones.ok()) return fail(bones.status().with_context(spec));
        j["reeb"]["skeleton"] = json::skeleton(*bones);
        int tips = 0;
        for (const SkeletonBone& bone : bones->bones) tips += bone.tip_vertex >= 0;
        text << "  skeleton (§5.5, κ = " << so.kappa << ", " << bones->levels << " level(s)): " << bones->joints.size() << " joints, "
             << bones->bones.size() << " bones (" << tips << " to tips), " << bones->segments << " segments\n";
        // Segments as colours, the skeleton's bones as lines.
        overlay.vertex_colors = segment_colors(bones->vertex_segment);
        std::vector<Eigen::Vector3d> points;
        std::vector<std::pair<int, int>> segments;
        std::vector<std::vector<Eigen::Vector3d>> lines;
        for (const SkeletonBone& bone : bones->bones) lines.push_back(bone.points);
        for (const auto& line : lines) {
          for (std::size_t p = 0; p < line.size(); ++p) {
            if (p > 0) segments.emplace_back(static_cast<int>(points.size()) - 1, static_cast<int>(points.size()));
            points.push_back(line[p]);
          }
        }
        overlay.line_points.resize(static_cast<Eigen::Index>(points.size()), 3);
        for (std::size_t p = 0; p < points.size(); ++p) overlay.line_points.row(static_cast<Eigen::Index>(p)) = points[p].transpose();
        overlay.line_segments.resize(static_cast<Eigen::Index>(segments.size()), 2);
        for (std::size_t q = 0; q < segments.size(); ++q) overlay.line_segments.row(static_cast<Eigen::Index>(q)) << segments[q].first, segments[q].second;
      }
      if (auto out = args->value("--gltf-out")) {
        auto glb = io::encode_glb(*mesh, {}, overlay);
        if (!glb.ok()) return fail(glb.status());
        Status s = io::write_file_bytes(*out, *glb);
        if (!s.ok()) return fail(s);
        j[args->has("--reeb") ? "reeb" : "adf"]["gltf_out"] = *out;
      }
    }
  }
  if (args->has("--json")) {
    print_json(j);
  } else {
    std::cout << spec << '\n' << text.str();
  }
  return 0;
}

}  // namespace turnstyle::cli
