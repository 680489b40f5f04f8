// `turnstyle analyze MESH [--outline] [--eigen K] [--adf T [--gltf-out FILE]] [--float32] [--json]`:
// symmetry axis and outline curve; Laplace–Beltrami eigenvalues with timings; ADF statistics
// and an ADF-coloured GLB.
#include <chrono>
#include <cmath>
#include <iostream>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "cli.h"
#include "results_json.h"
#include "turnstyle/io/gltf.h"
#include "turnstyle/io/mesh_io.h"
#include "turnstyle/mesh/repair.h"
#include "turnstyle/reeb/evolution.h"
#include "turnstyle/reeb/reeb.h"
#include "turnstyle/reeb/skeleton.h"
#include "turnstyle/shape/outline.h"
#include "turnstyle/spectral/diffusion.h"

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

/// --outline: the symmetry axis and the outline curve (§7.5.1).
Status analyze_outline(const std::string& spec, int samples, nlohmann::json& j, std::ostream& text) {
  TS_ASSIGN_OR_RETURN(const Outline o, outline_of(spec, samples));
  j["outline"] = json::outline(o);
  text << "  axis point [" << o.axis.point.transpose() << "], direction [" << o.axis.direction.transpose() << "]\n  height " << o.axis.height
       << ", rotational symmetry score " << o.axis.symmetry_score << "\n  outline: " << o.curve.rows() << " points, length "
       << curve_length(o.curve) << " (unit height)\n";
  return Status();
}

/// --salient: chapter 6, the normalized ADF's Reeb graphs from t_start ×1.1 to 10, tracked;
/// the salient regions (θ = 1/2, σ = 0.01).
Status analyze_salient(const std::string& spec, const std::string& t_start_text, double t_start, nlohmann::json& j, std::ostream& text) {
  TS_ASSIGN_OR_RETURN(const Mesh mesh, prepared_mesh(spec));
  EvolutionOptions eo;
  eo.t_start = t_start;
  const auto t0 = std::chrono::steady_clock::now();
  TS_ASSIGN_OR_RETURN(const CotanLaplacian L, cotan_laplacian(mesh));
  TS_ASSIGN_OR_RETURN(const SparseMatrix M, mass_matrix(mesh));
  auto b = adf_eigenbasis(L.L, M, eo.t_start);
  if (!b.ok()) {
    return b.status().with_context(spec + ": the ADF at t = " + t_start_text +
                                   " needs more of the spectrum than this mesh has; a coarse mesh needs a larger --t-start");
  }
  auto ev = track_reeb_evolution(mesh, *b, eo);
  if (!ev.ok()) return ev.status().with_context(spec);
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
  return Status();
}

/// The skeleton's bones as polylines of a GLB overlay.
void draw_bones(const Skeleton& bones, io::GlbOverlay& overlay) {
  std::vector<Eigen::Vector3d> points;
  std::vector<std::pair<int, int>> segments;
  for (const SkeletonBone& bone : bones.bones) {
    for (std::size_t p = 0; p < bone.points.size(); ++p) {
      if (p > 0) segments.emplace_back(static_cast<int>(points.size()) - 1, static_cast<int>(points.size()));
      points.push_back(bone.points[p]);
    }
  }
  overlay.line_points.resize(static_cast<Eigen::Index>(points.size()), 3);
  for (std::size_t p = 0; p < points.size(); ++p) overlay.line_points.row(static_cast<Eigen::Index>(p)) = points[p].transpose();
  overlay.line_segments.resize(static_cast<Eigen::Index>(segments.size()), 2);
  for (std::size_t q = 0; q < segments.size(); ++q) overlay.line_segments.row(static_cast<Eigen::Index>(q)) << segments[q].first, segments[q].second;
}

/// --reeb: the Reeb graph of the ADF at t and the §5.5 skeleton refined `refine` times; the
/// overlay gets the segments as colours and the bones as lines.
Status analyze_reeb(const Mesh& mesh, const Eigenbasis& b, const Eigen::VectorXd& adf, double t, int refine, nlohmann::json& j,
                    std::ostream& text, io::GlbOverlay& overlay) {
  const auto r0 = std::chrono::steady_clock::now();
  TS_ASSIGN_OR_RETURN(const ReebGraph g, reeb_graph(mesh, adf));
  const ReebSkeleton skeleton = reeb_skeleton(mesh, adf, g);
  const double reeb_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - r0).count();
  j["reeb"] = json::reeb(g, skeleton);
  j["reeb"]["function"] = "adf";
  j["reeb"]["t"] = t;
  j["reeb"]["seconds"] = reeb_s;
  text << "  Reeb graph of the ADF: " << g.nodes.size() << " nodes, " << g.edges.size() << " edges, " << g.loops() << " loop(s); "
       << g.critical.sources << " sources, " << g.critical.sinks << " sinks, " << g.critical.saddles << " saddles (" << reeb_s << " s)\n";
  SkeletonOptions so;
  so.t = t;
  so.refinements = refine;
  TS_ASSIGN_OR_RETURN(const Skeleton bones, adf_skeleton(mesh, b, so));
  j["reeb"]["skeleton"] = json::skeleton(bones);
  int tips = 0;
  for (const SkeletonBone& bone : bones.bones) tips += bone.tip_vertex >= 0;
  text << "  skeleton (§5.5, κ = " << so.kappa << ", " << bones.levels << " level(s)): " << bones.joints.size() << " joints, "
       << bones.bones.size() << " bones (" << tips << " to tips), " << bones.segments << " segments\n";
  overlay.vertex_colors = segment_colors(bones.vertex_segment);
  draw_bones(bones, overlay);
  return Status();
}

/// What --eigen, --adf and --reeb ask for.
struct SpectralRequest {
  bool eigen = false, adf = false, reeb = false, float32 = false;
  int k = 0;         ///< --eigen K (k < 1 is refused by the solver)
  double t = 0.5;    ///< --adf T or --t T
  int refine = 0;    ///< --refine with --reeb
  std::optional<std::string> gltf_out;
};

/// --eigen K: the K smallest eigenvalues with timings; --adf T / --reeb: the ADF (its
/// statistics, a GLB coloured by it) and the Reeb analysis.
Status analyze_spectral(const std::string& spec, const SpectralRequest& q, nlohmann::json& j, std::ostream& text) {
  TS_ASSIGN_OR_RETURN(const Mesh mesh, prepared_mesh(spec));
  const auto t0 = std::chrono::steady_clock::now();
  TS_ASSIGN_OR_RETURN(const CotanLaplacian L, cotan_laplacian(mesh));
  TS_ASSIGN_OR_RETURN(const SparseMatrix M, mass_matrix(mesh));
  const double build_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // --float32: eigenvectors stored in single precision (half the memory, EigenOptions::float_vectors).
  EigenOptions eo;
  eo.float_vectors = q.float32;
  const char* precision = eo.float_vectors ? "float32" : "double";
  if (q.eigen) {
    eo.k = q.k;
    auto b = laplace_eigenpairs(L.L, M, eo);
    if (!b.ok()) return b.status().with_context(spec);
    j["eigen"] = {{"k", q.k}, {"eigenvalues", std::vector<double>(b->values.data(), b->values.data() + b->values.size())},
                  {"zero_modes", b->zero_modes}, {"clamped_cotangents", L.clamped_cotangents},
                  {"timings", {{"operators_s", build_s}, {"solve_s", b->stats.seconds}}},
                  {"windows", b->stats.windows}, {"factorizations", b->stats.factorizations}, {"solves", b->stats.solves},
                  {"vectors", precision}};
    text << "  " << q.k << " eigenpairs in " << b->stats.seconds << " s (operators " << build_s << " s, " << b->stats.windows << " window(s), "
         << b->stats.solves << " solves); zero modes " << b->zero_modes << "\n  λ:";
    for (Eigen::Index i = 0; i < std::min<Eigen::Index>(b->values.size(), 12); ++i) text << ' ' << b->values(i);
    text << (b->values.size() > 12 ? " …" : "") << '\n';
  }
  if (!q.adf && !q.reeb) return Status();
  // --reeb refines its skeleton at t/2, t/4, ... (§5.5.4): the basis must reach the finest.
  auto b = adf_eigenbasis(L.L, M, q.t / std::pow(2.0, q.refine), kAdfDelta, eo);
  if (!b.ok()) return b.status().with_context(spec);
  TS_ASSIGN_OR_RETURN(const Eigen::VectorXd adf, auto_diffusion(*b, q.t));
  j["adf"] = {{"t", q.t}, {"eigenpairs", b->size()}, {"min", adf.minCoeff()}, {"max", adf.maxCoeff()},
              {"mean", M.diagonal().dot(adf) / M.diagonal().sum()}, {"vectors", precision}};
  text << "  ADF at t = " << q.t << " from " << b->size() << " eigenpairs: min " << adf.minCoeff() << ", max " << adf.maxCoeff() << '\n';
  io::GlbOverlay overlay;
  overlay.vertex_colors = ramp(adf);
  if (q.reeb) {
    Status s = analyze_reeb(mesh, *b, adf, q.t, q.refine, j, text, overlay);
    if (!s.ok()) return s.with_context(spec);
  }
  if (q.gltf_out) {
    TS_ASSIGN_OR_RETURN(const std::vector<std::uint8_t> glb, io::encode_glb(mesh, {}, overlay));
    TS_RETURN_IF_ERROR(io::write_file_bytes(*q.gltf_out, glb));
    j[q.reeb ? "reeb" : "adf"]["gltf_out"] = *q.gltf_out;
  }
  return Status();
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
  SpectralRequest q;
  q.eigen = args->has("--eigen"), q.adf = args->has("--adf"), q.reeb = args->has("--reeb"), q.float32 = args->has("--float32");
  q.gltf_out = args->value("--gltf-out");
  const std::string t_start_text = args->value("--t-start").value_or("0.01");
  double t_start = 0, refine = 1;
  try {
    if (auto s = args->value("--eigen")) q.k = static_cast<int>(parse_number(*s, "--eigen"));
    if (auto s = args->value("--adf")) q.t = parse_number(*s, "--adf");
    if (auto s = args->value("--t")) q.t = parse_number(*s, "--t");
    if (auto s = args->value("--refine")) refine = parse_number(*s, "--refine");
    t_start = parse_number(t_start_text, "--t-start");
  } catch (const std::invalid_argument& e) {
    return usage_error(e.what());
  }
  if (q.gltf_out && !q.adf && !q.reeb) return usage_error("--gltf-out goes with --adf T or --reeb");
  if (q.reeb) {
    if (!(refine >= 0 && refine <= 4 && refine == std::floor(refine))) return usage_error("--refine takes 0 … 4");
    q.refine = static_cast<int>(refine);
  }
  if (args->has("--salient") && !(t_start > 0 && t_start <= EvolutionOptions{}.t_end)) return usage_error("--t-start takes a time in (0, 10]");
  nlohmann::json j = {{"version", 1}, {"path", spec}};
  std::ostringstream text;
  if (args->has("--outline")) {
    if (Status s = analyze_outline(spec, static_cast<int>(*samples_flag), j, text); !s.ok()) return fail(s);
  }
  if (args->has("--salient")) {
    if (Status s = analyze_salient(spec, t_start_text, t_start, j, text); !s.ok()) return fail(s);
  }
  if (q.eigen || q.adf || q.reeb) {
    if (Status s = analyze_spectral(spec, q, j, text); !s.ok()) return fail(s);
  }
  if (args->has("--json")) {
    print_json(j);
  } else {
    std::cout << spec << '\n' << text.str();
  }
  return 0;
}

}  // namespace turnstyle::cli
