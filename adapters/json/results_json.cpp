#include "results_json.h"

#include <cmath>
#include <cstdio>

#include "turnstyle/shape/feature_blob.h"

namespace turnstyle::json {
namespace {

nlohmann::json problem(const ProblemCount& p) { return {{"count", p.count}, {"examples", p.examples}}; }

nlohmann::json polyline(const std::vector<Eigen::Vector3d>& points) {
  nlohmann::json line = nlohmann::json::array();
  for (const Eigen::Vector3d& p : points) line.push_back(vec3(p));
  return line;
}

}  // namespace

nlohmann::json vec3(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

nlohmann::json mesh_report(const MeshReport& r) {
  nlohmann::json comps = nlohmann::json::array();
  for (const auto& c : r.components) {
    comps.push_back({{"vertices", c.vertices}, {"faces", c.faces}, {"edges", c.edges},
                     {"boundary_loops", c.boundary_loops}, {"euler_characteristic", c.euler_characteristic},
                     {"genus", c.genus}, {"manifold", c.manifold}, {"orientable", c.orientable}});
  }
  return {{"vertices", r.num_vertices},
          {"faces", r.num_faces},
          {"edges", r.num_edges},
          {"bounds", {{"min", vec3(r.bounds.min)}, {"max", vec3(r.bounds.max)}}},
          {"surface_area", r.surface_area},
          {"boundary_loops", r.boundary_loops},
          {"euler_characteristic", r.euler_characteristic},
          {"components", comps},
          {"clean", r.clean()},
          {"problems",
           {{"nonfinite_vertices", problem(r.nonfinite_vertices)},
            {"out_of_range_faces", problem(r.out_of_range_faces)},
            {"degenerate_faces", problem(r.degenerate_faces)},
            {"duplicate_faces", problem(r.duplicate_faces)},
            {"nonmanifold_edges", problem(r.nonmanifold_edges)},
            {"nonmanifold_vertices", problem(r.nonmanifold_vertices)},
            {"inconsistent_edges", problem(r.inconsistent_edges)},
            {"isolated_vertices", problem(r.isolated_vertices)}}}};
}

nlohmann::json repair_report(const RepairedMesh& repaired) {
  return {{"actions", repaired.report.actions()}, {"vertices", repaired.mesh.num_vertices()}, {"faces", repaired.mesh.num_faces()}};
}

nlohmann::json outline(const Outline& o) {
  nlohmann::json curve = nlohmann::json::array();
  for (Eigen::Index i = 0; i < o.curve.rows(); ++i) curve.push_back({o.curve(i, 0), o.curve(i, 1)});
  return {{"axis", {{"point", vec3(o.axis.point)}, {"direction", vec3(o.axis.direction)}}},
          {"height", o.axis.height},
          {"symmetry_score", o.axis.symmetry_score},
          {"curve", curve}};
}

nlohmann::json reeb(const ReebGraph& g, const ReebSkeleton& skeleton) {
  nlohmann::json nodes = nlohmann::json::array(), edges = nlohmann::json::array(), sk = nlohmann::json::array();
  for (const ReebNode& n : g.nodes) nodes.push_back({{"vertex", n.vertex}, {"type", vertex_type_name(n.type)}, {"value", n.value}});
  std::vector<std::int64_t> sizes(g.edges.size(), 0);
  for (std::int32_t e : g.vertex_edge) ++sizes[static_cast<std::size_t>(e)];
  for (std::size_t e = 0; e < g.edges.size(); ++e) edges.push_back({{"start", g.edges[e].start}, {"end", g.edges[e].end}, {"vertices", sizes[e]}});
  for (const auto& points : skeleton.edge_points) sk.push_back(polyline(points));
  return {{"nodes", nodes},
          {"edges", edges},
          {"loops", g.loops()},
          {"components", g.components},
          {"critical", {{"sources", g.critical.sources}, {"sinks", g.critical.sinks}, {"saddles", g.critical.saddles},
                        {"saddle_multiplicity", g.critical.saddle_multiplicity}, {"boundary", g.critical.boundary}}},
          {"reeb_skeleton", sk},
          {"edge_sizes", sizes}};
}

nlohmann::json skeleton(const Skeleton& s) {
  nlohmann::json joints = nlohmann::json::array(), bones = nlohmann::json::array();
  for (const SkeletonJoint& j : s.joints) {
    joints.push_back({{"center", vec3(j.center)}, {"improvement", j.improvement}, {"vertices", j.vertices},
                      {"parent_bones", j.parent_bones}, {"child_bones", j.child_bones}});
  }
  for (const SkeletonBone& b : s.bones) {
    bones.push_back({{"start_joint", b.start_joint}, {"end_joint", b.end_joint}, {"tip_vertex", b.tip_vertex}, {"level", b.level},
                     {"vertices", b.vertices}, {"points", polyline(b.points)}});
  }
  std::vector<std::int64_t> sizes(static_cast<std::size_t>(s.segments), 0);
  for (std::int32_t seg : s.vertex_segment) ++sizes[static_cast<std::size_t>(seg)];
  return {{"joints", joints}, {"bones", bones}, {"segments", s.segments}, {"segment_sizes", sizes}, {"epsilon", s.epsilon},
          {"levels", s.levels}};
}

nlohmann::json metrics(const Model& m) {
  nlohmann::json out = nlohmann::json::array();
  for (std::size_t k = 0; k < m.metric_names.size(); ++k) {
    const double tcf = m.weights.tcf(static_cast<Eigen::Index>(k));
    out.push_back({{"name", m.metric_names[k]},
                   {"tcf", std::isnan(tcf) ? nlohmann::json() : nlohmann::json(tcf)},
                   {"sigma", m.weights.sigma(static_cast<Eigen::Index>(k))},
                   {"weight", m.weights.weight(static_cast<Eigen::Index>(k))}});
  }
  return out;
}

nlohmann::json prior(const std::string& prior_path, const Model& prior, const CarriedSides& carried) {
  return {{"path", prior_path}, {"learned_on", prior.style_names}, {"carried_function", carried.function}, {"carried_style", carried.style}};
}

std::string prior_line(const std::string& prior_path, const Model& prior, const CarriedSides& carried) {
  if (!carried.function && !carried.style) return "nothing carried from " + prior_path + ": the training labels learned both metrics";
  std::string sets;
  for (const std::string& name : prior.style_names) sets += (sets.empty() ? "" : ", ") + name;
  const char* sides = carried.function && carried.style ? "function and style metrics" : carried.function ? "function metric" : "style metric";
  return std::string(sides) + " carried from " + prior_path + " (learned on " + sets + ")";
}

nlohmann::json label_metric(const LabelMetric& metric) {
  auto side = [](const SideMetric& s, const char* name) {
    return nlohmann::json{{"learned", s.learned}, {"carried", s.carried}, {"triples", s.triples}, {"references", s.references}, {"rate", s.rate},
                          {"fallback_rate", s.fallback_rate}, {"reads", s.learned ? name : "D_f"}};
  };
  return {{"function", side(metric.function, "function metric")}, {"style", side(metric.style, "style metric")}};
}

std::string label_metric_line(const LabelMetric& metric) {
  auto side = [](const SideMetric& s, const char* name) {
    if (!s.learned) {
      return std::string(name) + ": D_f (nothing learned: " + std::to_string(s.triples) + " labelled triples against " +
             std::to_string(s.references) + " reference group" + (s.references == 1 ? "" : "s") + ")";
    }
    char rates[96];
    std::snprintf(rates, sizeof rates, " (%zu triples, diagonal property %.1f %% against D_f's %.1f %%)", s.triples, 100 * s.rate,
                  100 * s.fallback_rate);
    if (s.carried) {
      std::snprintf(rates, sizeof rates, " (%zu triples there, diagonal property %.1f %% against D_f's %.1f %%)", s.triples, 100 * s.rate,
                    100 * s.fallback_rate);
      return std::string(name) + ": carried from a prior model" + rates;
    }
    return std::string(name) + ": learned" + rates;
  };
  return side(metric.function, "function metric") + "; " + side(metric.style, "style metric");
}

nlohmann::json training(const std::string& model_path, const Model& model, std::size_t bytes) {
  return {{"version", 1},
          {"model", model_path},
          {"shapes", model.size()},
          {"styles", model.style_names},
          {"functions", model.function_names},
          {"descriptors", metric_set_name(model.metric_set)},
          {"outline", outline_metrics_name(model.outline_metrics)},
          {"consistency_defined", model.weights.consistency_defined},
          {"label_metric", label_metric(model.label_metric)},
          {"metrics", metrics(model)},
          {"bytes", bytes}};
}

nlohmann::json learned(const std::string& library_path, const LibraryModel& model) {
  const Model& m = model.metric;
  const LibraryLearning& l = model.learning;
  return {{"version", 1},
          {"library", library_path},
          {"descriptors", metric_set_name(m.metric_set)},
          {"outline", outline_metrics_name(m.outline_metrics)},
          {"options", feature_options_key(m.features)},
          {"shapes", l.library_shapes},
          {"sample_shapes", l.sample_shapes},
          {"sample_styles", l.sample_styles},
          {"pairs", l.pairs},
          {"sampled", l.sampled},
          {"consistency_defined", m.weights.consistency_defined},
          {"label_metric", label_metric(m.label_metric)},
          {"metrics", metrics(m)}};
}

nlohmann::json library_summary(const std::string& library_path, int schema_version, std::uintmax_t bytes, const LibrarySummary& summary) {
  return {{"version", 1},
          {"library", library_path},
          {"schema", schema_version},
          {"bytes", bytes},
          {"shapes", summary.shapes},
          {"styles", summary.by_style},
          {"functions", summary.by_function},
          {"options", summary.by_options}};
}

nlohmann::json library_search(const LibrarySearch& search) {
  return {{"indexed", search.indexed}, {"lists", search.lists}, {"entries", search.entries}, {"candidates", search.candidates}, {"note", search.note}};
}

std::string library_search_line(const LibrarySearch& search) {
  if (!search.indexed) return "library search: every shape compared (" + std::to_string(search.candidates) + "): " + search.note;
  return "library search: signature index, " + std::to_string(search.lists) + " lists and " + std::to_string(search.entries) + " entries read, " +
         std::to_string(search.candidates) + " shapes compared exactly";
}

nlohmann::json index_summary(const std::optional<LibraryIndexSummary>& index) {
  if (!index) return nullptr;
  return {{"entries", index->entries}, {"lists", index->lists}, {"dimensions", index->dimensions}, {"sample", index->sample}};
}

nlohmann::json library_indexes(const std::vector<LibraryIndexReport>& indexes) {
  nlohmann::json out = nlohmann::json::array();
  for (const LibraryIndexReport& r : indexes) {
    out.push_back({{"name", r.name}, {"entries", r.entries}, {"lists", r.lists}, {"dimensions", r.dimensions}, {"stale", r.stale}});
  }
  return out;
}

nlohmann::json classification(const std::string& path, const Classification& c, const std::vector<std::string>& style_names,
                              const std::vector<std::string>& function_names) {
  nlohmann::json styles = nlohmann::json::object(), functions = nlohmann::json::object();
  for (std::size_t s = 0; s < style_names.size(); ++s) {
    if (c.likelihoods.style_determined[s]) styles[style_names[s]] = c.likelihoods.style(static_cast<Eigen::Index>(s));
  }
  for (std::size_t f = 0; f < function_names.size(); ++f) {
    if (c.likelihoods.function_determined[f]) functions[function_names[f]] = c.likelihoods.function(static_cast<Eigen::Index>(f));
  }
  return {{"path", path},
          {"style", c.style >= 0 ? style_names[static_cast<std::size_t>(c.style)] : ""},
          {"function", c.function >= 0 ? function_names[static_cast<std::size_t>(c.function)] : ""},
          {"style_by", label_source(c.likelihoods.style_by_neighbour)},
          {"function_by", label_source(c.likelihoods.function_by_neighbour)},
          {"style_likelihoods", styles},
          {"function_likelihoods", functions}};
}

nlohmann::json sort_result(const std::vector<std::string>& paths, std::size_t first, const SortResult& sorted,
                           const std::vector<ShapeLabel>& given, const std::vector<std::string>& style_names,
                           const std::vector<std::string>& function_names, bool multistep) {
  nlohmann::json assignments = nlohmann::json::array();
  for (std::size_t i = 0; i < paths.size(); ++i) {
    const std::size_t k = first + i;
    const ShapeLabel& l = sorted.labels[k];
    assignments.push_back({{"path", paths[i]},
                           {"style", l.style >= 0 ? style_names[static_cast<std::size_t>(l.style)] : ""},
                           {"function", l.function >= 0 ? function_names[static_cast<std::size_t>(l.function)] : ""},
                           {"cost", sorted.cost[k]},
                           {"style_by", given[k].style >= 0 ? "given" : label_source(sorted.style_by_neighbour[k])},
                           {"function_by", given[k].function >= 0 ? "given" : label_source(sorted.function_by_neighbour[k])}});
  }
  return {{"version", 1}, {"multistep", multistep}, {"steps", sorted.steps}, {"assignments", assignments}};
}

nlohmann::json replacement(const std::string& missing, ReplacementStrategy strategy, const std::vector<LibraryCandidate>& ranked,
                           std::size_t top, bool with_ids) {
  nlohmann::json candidates = nlohmann::json::array();
  for (std::size_t i = 0; i < std::min(top, ranked.size()); ++i) {
    nlohmann::json j = {{"style", ranked[i].style}, {"path", ranked[i].source}, {"score", ranked[i].score}};
    if (with_ids) j["id"] = ranked[i].id;
    candidates.push_back(std::move(j));
  }
  return {{"version", 1}, {"missing", missing}, {"strategy", strategy_name(strategy)}, {"candidates", candidates}};
}

}  // namespace turnstyle::json
