#include "report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>

#include "turnstyle/io/mesh_io.h"
#include "turnstyle/mesh/normalize.h"
#include "turnstyle/spectral/diffusion.h"
#include "turnstyle/spectral/laplacian.h"
#include "turnstyle/synth/synthetic.h"

namespace turnstyle::cli {
namespace {

std::string fmt(double v, int digits = 2) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", digits, v);
  return b;
}

std::string escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '<') out += "&lt;";
    else if (c == '>') out += "&gt;";
    else if (c == '&') out += "&amp;";
    else out += c;
  }
  return out;
}

/// Blue (0) → white (0.5) → red (1).
std::string ramp(double t) {
  t = std::clamp(t, 0.0, 1.0);
  const int r = t < 0.5 ? static_cast<int>(255 * 2 * t) : 255, b = t > 0.5 ? static_cast<int>(255 * 2 * (1 - t)) : 255;
  const int g = static_cast<int>(255 * (1 - std::abs(2 * t - 1)));
  char c[16];
  std::snprintf(c, sizeof c, "#%02x%02x%02x", r, std::max(g, std::min(r, b)), b);
  return c;
}

/// Table 7.2: each piece's outline, mirrored about the axis, sets as rows, functions as columns.
std::string outline_figure(const Model& m) {
  const auto styles = m.style_names.size(), functions = m.function_names.size();
  std::size_t longest = 0;
  for (const std::string& name : m.style_names) longest = std::max(longest, name.size());
  const int cell = 70, label = std::max(60, 8 + 6 * static_cast<int>(longest));  // room for the style names at font size 11
  std::ostringstream s;
  s << "<svg class=\"figure\" id=\"outlines\" xmlns=\"http://www.w3.org/2000/svg\" width=\"" << label + cell * functions << "\" height=\""
    << 20 + cell * styles << "\">";
  for (std::size_t f = 0; f < functions; ++f) {
    s << "<text x=\"" << label + cell * f + cell / 2 << "\" y=\"14\" font-size=\"11\" text-anchor=\"middle\">" << escape(m.function_names[f]) << "</text>";
  }
  for (std::size_t i = 0; i < m.size(); ++i) {
    const ShapeLabel l = m.labels[i];
    if (!m.shapes[i].outline) continue;
    const Curve& c = *m.shapes[i].outline;
    const double x0 = label + cell * l.function + cell / 2.0, y0 = 20 + cell * (l.style + 1) - 6, scale = cell - 12;
    std::ostringstream pts;
    for (Eigen::Index k = 0; k < c.rows(); ++k) pts << fmt(x0 + scale * c(k, 0), 1) << ',' << fmt(y0 - scale * c(k, 1), 1) << ' ';
    for (Eigen::Index k = c.rows() - 1; k >= 0; --k) pts << fmt(x0 - scale * c(k, 0), 1) << ',' << fmt(y0 - scale * c(k, 1), 1) << ' ';
    s << "<polygon points=\"" << pts.str() << "\" fill=\"#c9d6e8\" stroke=\"#20406a\" stroke-width=\"0.8\"/>";
  }
  for (std::size_t st = 0; st < styles; ++st) {
    s << "<text x=\"4\" y=\"" << 20 + cell * st + cell / 2 << "\" font-size=\"11\">" << escape(m.style_names[st]) << "</text>";
  }
  s << "</svg>";
  return s.str();
}

/// Figure 7.14: `d` (D_f unless said otherwise) between all shapes ordered by function, then
/// style; darker = closer.
std::string heatmap_figure(const Model& m, const Eigen::MatrixXd& d, const std::string& id) {
  std::vector<std::size_t> order(m.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return std::pair(m.labels[a].function, m.labels[a].style) < std::pair(m.labels[b].function, m.labels[b].style);
  });
  const double px = std::max(4.0, 450.0 / static_cast<double>(m.size()));
  const double top = d.maxCoeff() > 0 ? d.maxCoeff() : 1.0;
  std::ostringstream s;
  const double side = px * static_cast<double>(m.size());
  s << "<svg class=\"figure\" id=\"" << id << "\" xmlns=\"http://www.w3.org/2000/svg\" width=\"" << side + 60 << "\" height=\"" << side + 20 << "\">";
  for (std::size_t r = 0; r < order.size(); ++r) {
    for (std::size_t c = 0; c < order.size(); ++c) {
      const int g = static_cast<int>(255 * std::sqrt(std::max(0.0, d(static_cast<Eigen::Index>(order[r]), static_cast<Eigen::Index>(order[c]))) / top));
      s << "<rect x=\"" << fmt(px * static_cast<double>(c), 1) << "\" y=\"" << fmt(px * static_cast<double>(r), 1) << "\" width=\"" << fmt(px + 0.3, 1)
        << "\" height=\"" << fmt(px + 0.3, 1) << "\" fill=\"rgb(" << g << ',' << g << ',' << g << ")\"/>";
    }
  }
  // Function block labels along the right edge.
  for (std::size_t f = 0; f < m.function_names.size(); ++f) {
    std::size_t first = order.size(), count = 0;
    for (std::size_t r = 0; r < order.size(); ++r) {
      if (m.labels[order[r]].function == static_cast<int>(f)) first = std::min(first, r), ++count;
    }
    if (count == 0) continue;
    s << "<text x=\"" << side + 4 << "\" y=\"" << fmt(px * (static_cast<double>(first) + static_cast<double>(count) / 2.0) + 4, 1)
      << "\" font-size=\"10\">" << escape(m.function_names[f]) << "</text>";
  }
  s << "</svg>";
  return s.str();
}

/// Figure 7.25: exp(−2 TCF_k / mean TCF) per descriptor, as bars.
std::string weights_figure(const Model& m, const std::string& id) {
  const auto k = m.metric_names.size();
  const double bar = 9, height = 160;
  std::vector<double> w(k, 0.0);
  for (std::size_t i = 0; i < k; ++i) w[i] = m.weights.weight(static_cast<Eigen::Index>(i)) * m.weights.sigma(static_cast<Eigen::Index>(i));
  const double top = std::max(1e-12, *std::max_element(w.begin(), w.end()));
  std::ostringstream s;
  s << "<svg class=\"figure\" id=\"" << id << "\" xmlns=\"http://www.w3.org/2000/svg\" width=\"" << bar * static_cast<double>(k) + 20
    << "\" height=\"" << height + 120 << "\">";
  for (std::size_t i = 0; i < k; ++i) {
    const double h = height * w[i] / top, x = 10 + bar * static_cast<double>(i);
    s << "<rect x=\"" << fmt(x, 1) << "\" y=\"" << fmt(height - h, 1) << "\" width=\"" << bar - 1 << "\" height=\"" << fmt(h, 1)
      << "\" fill=\"#3b6ea8\"><title>" << escape(m.metric_names[i]) << ": " << fmt(w[i], 3) << "</title></rect>";
    s << "<text transform=\"translate(" << fmt(x + 6, 1) << ',' << height + 4 << ") rotate(70)\" font-size=\"7\">" << escape(m.metric_names[i]) << "</text>";
  }
  s << "</svg>";
  return s.str();
}

/// Figure 7.17: the example query's ranking per strategy, as horizontal bars (shorter = closer).
std::string ranking_figure(const TeethExperiment& t) {
  const double row = 13, width = 150;
  std::size_t rows = 0;
  for (const auto& r : t.example_rankings) rows = std::max(rows, r.second.size());
  std::ostringstream s;
  s << "<svg class=\"figure\" id=\"replacement\" xmlns=\"http://www.w3.org/2000/svg\" width=\"" << (width + 60) * static_cast<double>(t.example_rankings.size()) + 10
    << "\" height=\"" << row * static_cast<double>(rows) + 30 << "\">";
  for (std::size_t k = 0; k < t.example_rankings.size(); ++k) {
    const auto& [strategy, list] = t.example_rankings[k];
    const double x0 = 10 + (width + 60) * static_cast<double>(k);
    s << "<text x=\"" << x0 << "\" y=\"12\" font-size=\"11\" font-weight=\"bold\">" << escape(strategy) << "</text>";
    double top = 1e-12;
    for (const auto& c : list) top = std::max(top, c.second);
    for (std::size_t i = 0; i < list.size(); ++i) {
      const double y = 20 + row * static_cast<double>(i);
      s << "<text x=\"" << x0 << "\" y=\"" << y + 9 << "\" font-size=\"10\">" << escape(list[i].first) << "</text>";
      s << "<rect x=\"" << x0 + 16 << "\" y=\"" << y + 1 << "\" width=\"" << fmt(width * list[i].second / top, 1) << "\" height=\"" << row - 3
        << "\" fill=\"" << (i == 0 ? "#c0392b" : "#7f8c8d") << "\"/>";
    }
  }
  s << "</svg>";
  return s.str();
}

/// Segment colour (golden-ratio hues) for a Reeb edge id, shaded by `light` in [0, 1].
std::string segment_colour(std::int32_t id, double light) {
  const double h = std::fmod(0.618033988749895 * (id + 1), 1.0) * 6.0, x = 1.0 - std::abs(std::fmod(h, 2.0) - 1.0);
  const double rgb[6][3] = {{1, x, 0}, {x, 1, 0}, {0, 1, x}, {0, x, 1}, {x, 0, 1}, {1, 0, x}};
  const double* p = rgb[static_cast<int>(h) % 6];
  char c[16];
  auto channel = [&](double v) { return static_cast<int>(255 * std::clamp((0.25 + 0.65 * v) * (0.45 + 0.55 * light), 0.0, 1.0)); };
  std::snprintf(c, sizeof c, "#%02x%02x%02x", channel(p[0]), channel(p[1]), channel(p[2]));
  return c;
}

/// The shape seen along its third principal axis, triangles painted back to front in the
/// colour of their Reeb edge, the skeleton drawn over it.
std::string reeb_figure(const ReebFigure& r) {
  const PcaFrame frame = pca_frame(r.mesh);
  const Eigen::Index nv = r.mesh.num_vertices();
  Eigen::MatrixXd p(nv, 3);
  for (Eigen::Index v = 0; v < nv; ++v) p.row(v) = (frame.axes.transpose() * (r.mesh.positions.row(v).transpose() - frame.centre)).transpose();
  const Eigen::Vector3d lo = p.colwise().minCoeff(), hi = p.colwise().maxCoeff();
  const double size = 420, scale = size / std::max(hi.x() - lo.x(), hi.y() - lo.y());
  auto sx = [&](double x) { return 10 + scale * (x - lo.x()); };
  auto sy = [&](double y) { return 10 + scale * (hi.y() - y); };
  std::vector<std::pair<double, Eigen::Index>> order;
  for (Eigen::Index t = 0; t < r.mesh.num_faces(); ++t) {
    order.emplace_back(p(r.mesh.triangles(t, 0), 2) + p(r.mesh.triangles(t, 1), 2) + p(r.mesh.triangles(t, 2), 2), t);
  }
  std::sort(order.begin(), order.end());
  std::ostringstream s;
  s << "<svg class=\"figure\" id=\"reeb\" xmlns=\"http://www.w3.org/2000/svg\" width=\"" << fmt(scale * (hi.x() - lo.x()) + 20, 0) << "\" height=\""
    << fmt(scale * (hi.y() - lo.y()) + 20, 0) << "\">";
  for (const auto& [depth, t] : order) {
    const Eigen::Vector3d a = p.row(r.mesh.triangles(t, 0)), b = p.row(r.mesh.triangles(t, 1)), c = p.row(r.mesh.triangles(t, 2));
    const Eigen::Vector3d n = (b - a).cross(c - a).normalized();
    const std::string colour = segment_colour(r.skeleton.vertex_segment[static_cast<std::size_t>(r.mesh.triangles(t, 0))], std::abs(n.z()));
    s << "<polygon points=\"" << fmt(sx(a.x()), 1) << ',' << fmt(sy(a.y()), 1) << ' ' << fmt(sx(b.x()), 1) << ',' << fmt(sy(b.y()), 1) << ' '
      << fmt(sx(c.x()), 1) << ',' << fmt(sy(c.y()), 1) << "\" fill=\"" << colour << "\" stroke=\"" << colour << "\" stroke-width=\"0.4\"/>";
  }
  for (const SkeletonBone& bone : r.skeleton.bones) {
    s << "<polyline fill=\"none\" stroke=\"#111\" stroke-width=\"2\" points=\"";
    for (const Eigen::Vector3d& q : bone.points) {
      const Eigen::Vector3d v = frame.axes.transpose() * (q - frame.centre);
      s << fmt(sx(v.x()), 1) << ',' << fmt(sy(v.y()), 1) << ' ';
    }
    s << "\"/>";
  }
  for (const SkeletonJoint& j : r.skeleton.joints) {
    const Eigen::Vector3d v = frame.axes.transpose() * (j.center - frame.centre);
    s << "<circle cx=\"" << fmt(sx(v.x()), 1) << "\" cy=\"" << fmt(sy(v.y()), 1) << "\" r=\"5\" fill=\""
      << (j.improvement ? "#c0392b" : "#2471a3") << "\" stroke=\"#111\"/>";
  }
  s << "</svg>";
  return s.str();
}

std::string table_html(const std::vector<RunMismatch>& runs, const Model& m) {
  std::ostringstream s;
  s << "<table><tr><th>style \\ function</th>";
  for (const auto& f : m.function_names) s << "<th>" << escape(f) << "</th>";
  s << "</tr>";
  for (std::size_t st = 0; st < m.style_names.size(); ++st) {
    s << "<tr><th>" << escape(m.style_names[st]) << "</th>";
    for (const RunMismatch& r : runs) {
      if (r.style != static_cast<int>(st)) continue;
      const double t = std::min(1.0, r.total / 16.0);
      s << "<td style=\"background:" << ramp(0.5 + t / 2) << "\">" << r.total << '/' << r.function_wrong << '/' << r.style_wrong << "</td>";
    }
    s << "</tr>";
  }
  const Eigen::Vector3d mean = mean_mismatches(runs);
  s << "</table><p>mean mismatches per run: <b>" << fmt(mean(0), 1) << " total / " << fmt(mean(1), 1) << " function / " << fmt(mean(2), 1)
    << " style</b></p>";
  return s.str();
}

/// The function confusion matrix summed over `runs` (rows: true function, columns: the
/// function the sort gave), with each row's share right.
std::string confusion_html(const std::vector<RunMismatch>& runs, const Model& m) {
  const std::size_t f = m.function_names.size();
  std::vector<int> sum(f * f, 0);
  for (const RunMismatch& r : runs) {
    for (std::size_t i = 0; i < r.confusion.size() && i < sum.size(); ++i) sum[i] += r.confusion[i];
  }
  std::ostringstream s;
  s << "<table class=\"confusion\"><tr><th>true \\ sorted as</th>";
  for (const auto& name : m.function_names) s << "<th>" << escape(name) << "</th>";
  s << "<th>right</th></tr>";
  for (std::size_t t = 0; t < f; ++t) {
    int row = 0;
    for (std::size_t a = 0; a < f; ++a) row += sum[t * f + a];
    s << "<tr><th>" << escape(m.function_names[t]) << "</th>";
    for (std::size_t a = 0; a < f; ++a) {
      const double share = row > 0 ? static_cast<double>(sum[t * f + a]) / row : 0.0;
      s << "<td style=\"background:" << (a == t ? ramp(0.5 - share / 2) : ramp(0.5 + share / 2)) << "\">" << sum[t * f + a] << "</td>";
    }
    s << "<td>" << (row > 0 ? fmt(100.0 * sum[t * f + t] / row, 0) + " %" : std::string("–")) << "</td></tr>";
  }
  s << "</table>";
  return s.str();
}

/// Each scan's verdict (verdict.h): whether its outline and descriptors can be trusted, and why.
std::string verdicts_html(const Model& m, const std::vector<FeatureVerdict>& verdicts) {
  std::ostringstream s;
  int doubtful = 0;
  for (const FeatureVerdict& v : verdicts) doubtful += !v.trusted();
  s << "<p>" << verdicts.size() - static_cast<std::size_t>(doubtful) << " of " << verdicts.size()
    << " scans trusted throughout.</p><table class=\"verdicts\"><tr><th>scan</th><th>style</th><th>function</th><th>outline</th>"
       "<th>descriptors</th><th>notes</th></tr>";
  for (std::size_t i = 0; i < verdicts.size() && i < m.size(); ++i) {
    const FeatureVerdict& v = verdicts[i];
    std::string notes;
    for (const std::string& n : v.notes) notes += (notes.empty() ? "" : "; ") + n;
    auto cell = [](bool trusted) { return std::string("<td style=\"background:") + (trusted ? "#d5f0d5\">trusted" : "#f6d5cc\">doubtful") + "</td>"; };
    s << "<tr><td>" << escape(m.paths[i]) << "</td><td>" << escape(m.style_names[static_cast<std::size_t>(m.labels[i].style)]) << "</td><td>"
      << escape(m.function_names[static_cast<std::size_t>(m.labels[i].function)]) << "</td>" << cell(v.outline_trusted)
      << cell(v.descriptors_trusted) << "<td style=\"text-align:left\">" << escape(notes) << "</td></tr>";
  }
  s << "</table>";
  return s.str();
}

const char* kReportStyle =
    "body{font-family:sans-serif;margin:24px;max-width:1100px}table{border-collapse:collapse;font-size:12px}"
    "td,th{border:1px solid #bbb;padding:2px 6px;text-align:center}h2{margin-top:32px}.pair{display:flex;gap:32px;flex-wrap:wrap}";

Status write_html(const std::filesystem::path& dir, const std::string& html) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return Status(ErrorCode::kIoError, "cannot create the report folder '" + dir.string() + "'");
  return io::write_file_bytes(dir / "index.html", std::span(reinterpret_cast<const std::uint8_t*>(html.data()), html.size()));
}

}  // namespace

Result<ReebFigure> tentacles_reeb_figure(double t) {
  ReebFigure r;
  r.t = t;
  r.mesh = synth::tentacles({0.7, 1.1, 1.5, 1.9}, 4, 7).mesh;
  TS_ASSIGN_OR_RETURN(CotanLaplacian L, cotan_laplacian(r.mesh));
  TS_ASSIGN_OR_RETURN(SparseMatrix M, mass_matrix(r.mesh));
  TS_ASSIGN_OR_RETURN(Eigenbasis basis, adf_eigenbasis(L.L, M, t / 2));
  TS_ASSIGN_OR_RETURN(Eigen::VectorXd adf, auto_diffusion(basis, t));
  TS_ASSIGN_OR_RETURN(r.graph, reeb_graph(r.mesh, adf));
  SkeletonOptions o;
  o.t = t;
  o.refinements = 1;
  TS_ASSIGN_OR_RETURN(r.skeleton, adf_skeleton(r.mesh, basis, o));
  return r;
}

/// The live session's groups: each scan's own labels beside the group's decision, and the
/// replacement candidates (the JSON lines of docs/json.md, as tables).
std::string live_session_html(const std::vector<LiveGroup>& live) {
  std::ostringstream h;
  h << "<h2>Live session: decisions per group (§7.2.2, §7.3.2)</h2><p>Each group's scans were streamed by the scanner simulator "
       "through the loopback link into the session loop (journaled, processed on two workers); when the scanner ended the group, its "
       "decision lines followed from the features and likelihoods already computed.</p>";
  for (const LiveGroup& g : live) {
    const nlohmann::json first = nlohmann::json::parse(g.decisions.front());
    h << "<h3>" << escape(g.title) << "</h3><p>" << escape(first["type"].get<std::string>()) << ", " << fmt(g.decision_ms, 1)
      << " ms after the group's last scan result: " << g.sorted_right << " of " << g.names.size() << " right (each scan alone: "
      << g.classified_right << ").</p><table class=\"live\"><tr><th>scan</th><th>source</th><th>its own labels</th><th>group decision</th></tr>";
    std::map<std::uint64_t, std::string> decided;
    for (const auto& a : first.value("assignments", first.value("functions", nlohmann::json::array()))) {
      decided[a["scan_id"].get<std::uint64_t>()] = (a.contains("style") ? a["style"].get<std::string>() + " / " : std::string()) + a["function"].get<std::string>();
    }
    for (std::size_t i = 0; i < g.scan_lines.size(); ++i) {
      const nlohmann::json s = nlohmann::json::parse(g.scan_lines[i]);
      const std::uint64_t id = s["scan_id"].get<std::uint64_t>();
      h << "<tr><td>" << id << "</td><td>" << escape(g.names[id - 1]) << "</td><td>" << escape(s.value("style", "") + " / " + s.value("function", ""))
        << "</td><td>" << escape(decided[id]) << "</td></tr>";
    }
    h << "</table>";
    for (const std::string& line : g.decisions) {
      const nlohmann::json d = nlohmann::json::parse(line);
      if (d["type"] != "group_replace") continue;
      h << "<p>Missing " << escape(d["missing"].get<std::string>()) << " (" << escape(d["strategy"].get<std::string>()) << "): ";
      for (const auto& c : d.value("candidates", nlohmann::json::array())) {
        h << c["rank"].get<int>() << ". " << escape(c["path"].get<std::string>()) << " (" << fmt(c["distance"].get<double>()) << ") ";
      }
      h << "</p>";
    }
  }
  return h.str();
}

/// The demo's teeth sections (Table 7.10, §7.5.3, Figure 7.17) of `t`.
std::string teeth_sections_html(const TeethExperiment& t) {
  std::ostringstream h;
  h << "<h2>Teeth: TCF when the weights are learned on a subset of mouths (Table 7.10)</h2><p>TCF of D<sub>f</sub> on all teeth: consistency-weighted "
    << fmt(total_consistency(t.model.function_consistency)) << ", equal weights " << fmt(t.tcf_equal_weights)
    << ".</p><table><tr><th>training mouths</th><th>TCF on all</th></tr>";
  for (const auto& [name, value] : t.subset_tcf) h << "<tr><td>" << name << "</td><td>" << fmt(value) << "</td></tr>";
  h << "</table><h2>Replacing a missing tooth (§7.5.3, Figure 7.17)</h2><p>Every style in turn is the patient and every tooth type in "
       "turn is missing; the other styles are the library. Top candidate is the mirror side (or, for D and F, the duplicate mouth):</p><table>"
       "<tr><th>strategy</th><th>hits</th></tr>";
  for (const ReplacementScore& s : t.replacement) {
    h << "<tr><td>" << s.strategy << "</td><td>" << s.top_is_counterpart << " / " << s.queries << "</td></tr>";
  }
  h << "</table><p>Ranking of the library's styles for patient " << escape(t.example_style) << ", missing " << escape(t.example_function)
    << " (shorter bar = closer; red = chosen):</p>" << ranking_figure(t);
  return h.str();
}

Status write_report(const std::filesystem::path& dir, const DemoReport& r) {
  std::ostringstream h;
  h << "<!DOCTYPE html><html><head><meta charset=\"utf-8\"><title>turnstyle demo report</title><style>" << kReportStyle
    << "</style></head><body><h1>turnstyle demo</h1>";
  h << "<p>Synthetic chess sets and teeth, every scan a Draco-compressed GLB decoded and processed by the Processor "
       "(prepare → outline → descriptors), then trained, sorted and queried as in chapter 7 of the thesis.</p><table><tr><th>step</th><th>seconds</th></tr>";
  for (const auto& [step, seconds] : r.timings) h << "<tr><td>" << escape(step) << "</td><td>" << fmt(seconds, 1) << "</td></tr>";
  h << "</table>";
  h << live_session_html(r.live);
  const Model& co = r.chess_outline.model;
  h << "<h2>Outline curves per set (Table 7.2)</h2>" << outline_figure(co);
  h << "<h2>Outline distance between the pieces (Figure 7.14)</h2><p>The outline metrics summed with equal weight, each over its "
       "median distance: no label is read (each run's D<sub>f</sub> is this with its own σ's). Ordered by function, then set; darker "
       "is closer.</p>"
    << heatmap_figure(co, r.outline_distances.size() > 0 ? r.outline_distances : co.combined, "heatmap");
  struct Block {
    const char* title;
    const std::vector<RunMismatch>* runs;
    const Model* model;
    const char* thesis;
  } blocks[] = {
      {"Single-step assignment, outline curves (Table 7.3)", &r.chess_outline.single, &co, "17.6 / 10.4 / 11.2"},
      {"Multi-step assignment, outline curves (Table 7.4)", &r.chess_outline.multistep, &co, "14.8 / 8.7 / 9.6"},
      {"Single-step assignment, 3D descriptors (Table 7.11)", &r.chess_3d.single, &r.chess_3d.model, "16.1 / 7.9 / 15.6"},
      {"Multi-step assignment, 3D descriptors (Table 7.12)", &r.chess_3d.multistep, &r.chess_3d.model, "12.1 / 6.4 / 11.6"},
  };
  for (const Block& b : blocks) {
    h << "<h2>" << b.title << "</h2><p>Training set: one set (row) and one function (column); weights from those labels alone; "
         "cells are mismatched total/function/style of the remaining pieces. The thesis's means on its scanned sets: "
      << b.thesis << ".</p>" << table_html(*b.runs, *b.model);
  }
  h << "<h2>Consistency weights per descriptor (Figure 7.25)</h2><div class=\"pair\"><div><p>chess, 3D descriptors</p>"
    << weights_figure(r.chess_3d.model, "weights-chess") << "</div><div><p>teeth</p>" << weights_figure(r.teeth.model, "weights-teeth") << "</div></div>";
  h << teeth_sections_html(r.teeth);
  h << "<h2>Reeb graph of the ADF: segmentation and skeleton (§2.2, §5.5)</h2><p>The tentacles shape, ADF at t = " << fmt(r.reeb.t, 2)
    << ": " << r.reeb.graph.nodes.size() << " nodes, " << r.reeb.graph.edges.size() << " edges, " << r.reeb.graph.loops()
    << " loops; its joint/bone skeleton (§5.5.3, κ = 0.05, refined once at t/2): " << r.reeb.skeleton.joints.size() << " joint(s), "
    << r.reeb.skeleton.bones.size() << " bones, " << r.reeb.skeleton.segments << " segments (colours). Black lines are the bones (level-set "
       "centroids), circles the joint centres (red: improvement joints, blue: regular).</p>"
    << reeb_figure(r.reeb);
  h << "<p><small>" << escape(r.command) << "</small></p></body></html>\n";
  return write_html(dir, h.str());
}

Status write_teeth_report(const std::filesystem::path& dir, const TeethReport& r) {
  const TeethExperiment& t = *r.experiment;
  const Model& m = t.model;
  std::ostringstream h;
  h << "<!DOCTYPE html><html><head><meta charset=\"utf-8\"><title>turnstyle teeth experiment: " << escape(r.data) << "</title><style>"
    << kReportStyle << "</style></head><body><h1>Teeth on " << escape(r.data) << "</h1>";
  h << "<p>" << m.size() << " crowns, " << m.style_names.size() << " styles × " << m.function_names.size()
    << " tooth types; 3D descriptors; D<sub>f</sub> weighted by eq. 7.5 with every label (the thesis's §7.5.2 setting) unless a "
       "section says otherwise.</p>";
  h << "<h2>Distances between the crowns (Figure 7.14)</h2><p>D<sub>f</sub>, ordered by tooth type, then style; darker is closer.</p>"
    << heatmap_figure(m, m.combined, "heatmap");
  h << "<h2>Consistency weights per descriptor (Figure 7.25)</h2>" << weights_figure(m, "weights-teeth");
  h << "<h2>Tooth-type confusion, each style a new patient</h2><p>Each style in turn: its crowns sorted as one new style under the "
       "uniqueness constraint (§7.2.2) against the other styles, with the function and style metrics learned on those alone (as "
       "<code>train</code> on them would); true type "
       "(row) against the type the sort gave (column).</p>"
    << confusion_html(t.new_patient, m);
  h << teeth_sections_html(t);
  h << "<h2>Verdicts per scan</h2>" << verdicts_html(m, t.verdicts);
  h << "<p><small>" << escape(r.command) << "</small></p></body></html>\n";
  return write_html(dir, h.str());
}

Status write_chess_report(const std::filesystem::path& dir, const ChessReport& r) {
  const ChessExperiment& e = *r.experiment;
  const Model& m = e.model;
  const bool all_labels = e.weights == ChessWeights::kAllLabels;
  std::ostringstream h;
  h << "<!DOCTYPE html><html><head><meta charset=\"utf-8\"><title>turnstyle chess experiment: " << escape(r.data)
    << "</title><style>" << kReportStyle << "</style></head><body><h1>Chess sorting on " << escape(r.data) << "</h1>";
  h << "<p>" << m.size() << " pieces, " << m.style_names.size() << " sets × " << m.function_names.size() << " functions; descriptors <b>"
    << metric_set_name(m.metric_set) << "</b>; " << e.single.size() << " runs, each with one set and one function known (§7.5.1). Weights: <b>"
    << (all_labels ? "learned with every label, the unknowns' included (the thesis's §7.5.6 setting)"
                   : "from each run's training labels only (equal weight per family of metrics where eq. 7.5 is undefined)")
    << "</b>.</p>";
  if (m.shapes.empty() || m.shapes.front().outline) {
    h << "<h2>Outline curves (sets × functions)</h2>" << outline_figure(m);
  }
  h << "<h2>Distances between the pieces</h2><p>"
    << (all_labels ? "D<sub>f</sub> of every label (eq. 7.5), what every run sorts with."
                   : "The metrics summed with equal weight per family, each over its median distance: no label is read (each run's "
                     "D<sub>f</sub> is this with its own σ's).")
    << " Ordered by function, then set; darker is closer.</p>" << heatmap_figure(m, r.distances, "heatmap");
  const std::pair<const char*, const std::vector<RunMismatch>*> steps[] = {{"single-step", &e.single}, {"multi-step", &e.multistep}};
  for (const auto& [name, runs] : steps) {
    h << "<h2>Function confusion, " << name << " assignment</h2><p>Every unknown piece of every run: its true function (row) and "
         "the function the sort gave it (column).</p>" << confusion_html(*runs, m);
    h << "<h2>Mismatches per run, " << name << " assignment</h2><p>Training set: one set (row) and one function (column); cells are "
         "mismatched total/function/style of the remaining pieces.</p>" << table_html(*runs, m);
  }
  h << "<h2>Verdicts per scan</h2>" << verdicts_html(m, e.verdicts);
  h << "<p><small>" << escape(r.command) << "</small></p></body></html>\n";
  return write_html(dir, h.str());
}

}  // namespace turnstyle::cli
