// `turnstyle outline MESH... --svg FILE` and `outline --manifest MANIFEST --svg FILE`: outline
// curves in a grid (rows of ten, or sets × functions), each drawn as the full silhouette
// (mirrored about its axis), in the layout of thesis Table 7.2.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "cli.h"
#include "turnstyle/io/manifest.h"
#include "turnstyle/shape/outline.h"

namespace turnstyle::cli {

Result<Outline> outline_of(const std::string& spec, int samples);

/// One silhouette of the drawing: its curve (unit height, (radius, height) columns), label and cell.
struct OutlineCell {
  Curve curve;
  std::string label;
  std::size_t row = 0, column = 0;
};

/// Text for SVG: &, <, > and quotes escaped.
std::string xml_text(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

/// SVG with the silhouettes in a grid of cells, each mirrored about its axis and labelled;
/// `row_names` and `column_names` (either may be empty) head the rows and the columns.
std::string outline_svg(const std::vector<OutlineCell>& cells, const std::vector<std::string>& row_names,
                        const std::vector<std::string>& column_names) {
  const double cell = 140, scale = 100, margin = 20;
  const double left = row_names.empty() ? 0 : 130, top = column_names.empty() ? 0 : 20;
  std::size_t rows = 1, columns = 1;
  for (const OutlineCell& c : cells) rows = std::max(rows, c.row + 1), columns = std::max(columns, c.column + 1);
  columns = std::max(columns, column_names.size());
  rows = std::max(rows, row_names.size());
  std::ostringstream s;
  s.precision(4);
  const double width = left + cell * static_cast<double>(columns), height = top + (cell + 2 * margin) * static_cast<double>(rows);
  s << R"(<svg xmlns="http://www.w3.org/2000/svg" width=")" << width << R"(" height=")" << height << R"(" viewBox="0 0 )" << width << ' '
    << height << R"(" font-family="sans-serif" font-size="10">)" << '\n';
  for (std::size_t c = 0; c < column_names.size(); ++c) {
    s << R"(<text text-anchor="middle" font-weight="bold" x=")" << left + cell * (static_cast<double>(c) + 0.5) << "\" y=\"" << top - 6
      << "\">" << xml_text(column_names[c]) << "</text>\n";
  }
  for (std::size_t r = 0; r < row_names.size(); ++r) {
    s << R"(<text font-weight="bold" x="4" y=")" << top + (cell + 2 * margin) * static_cast<double>(r) + margin + scale / 2 << "\">"
      << xml_text(row_names[r]) << "</text>\n";
  }
  for (const OutlineCell& k : cells) {
    const double cx = left + cell * (static_cast<double>(k.column) + 0.5);
    const double base = top + (cell + 2 * margin) * static_cast<double>(k.row) + margin + scale + 10;
    s << R"(<path fill="#d8dee9" stroke="#2e3440" stroke-width="1" d="M)";
    const Curve& c = k.curve;
    for (Eigen::Index i = 0; i < c.rows(); ++i) s << (i ? " L" : "") << cx + scale * 0.5 * c(i, 0) << ',' << base - scale * c(i, 1);
    for (Eigen::Index i = c.rows() - 1; i >= 0; --i) s << " L" << cx - scale * 0.5 * c(i, 0) << ',' << base - scale * c(i, 1);
    s << " Z\"/>\n";
    s << R"(<line stroke="#bf616a" stroke-dasharray="3,3" x1=")" << cx << "\" y1=\"" << base << "\" x2=\"" << cx << "\" y2=\""
      << base - scale << "\"/>\n";
    s << R"(<text text-anchor="middle" x=")" << cx << "\" y=\"" << base + 18 << "\">" << xml_text(k.label) << "</text>\n";
  }
  s << "</svg>\n";
  return s.str();
}

namespace {

/// Position of `name` in `names`, appended when new (order of first appearance).
std::size_t index_of(std::vector<std::string>& names, const std::string& name) {
  const auto it = std::find(names.begin(), names.end(), name);
  if (it != names.end()) return static_cast<std::size_t>(it - names.begin());
  names.push_back(name);
  return names.size() - 1;
}

constexpr std::size_t kColumnsPerRow = 10;  ///< for meshes given without a manifest

}  // namespace

int cmd_outline(const std::vector<std::string>& argv) {
  auto args = parse_args(argv, {"--svg", "--samples", "--manifest"}, {});
  if (!args.ok()) return usage_error(args.status().message());
  const auto manifest = args->value("--manifest");
  if (args->positional.empty() == !manifest) return usage_error("outline needs MESH... or --manifest MANIFEST");
  const auto svg = args->value("--svg");
  if (!svg) return usage_error("outline needs --svg FILE");
  const auto samples = count_flag(*args, "--samples", 2, kMaxOutlineSamples, 256);
  if (!samples.ok()) return usage_error(samples.status().message());
  // Rows of ten meshes; with a manifest one row per style and one column per function (a
  // missing label: a row or column of its own, headed "?").
  std::vector<OutlineCell> cells;
  std::vector<std::string> styles, functions;
  std::vector<std::pair<std::string, io::ManifestEntry>> inputs;
  if (manifest) {
    auto entries = io::read_manifest(*manifest);
    if (!entries.ok()) return fail(entries.status());
    for (io::ManifestEntry& e : *entries) inputs.emplace_back(e.file.string(), std::move(e));
  } else {
    for (const auto& spec : args->positional) inputs.emplace_back(spec, io::ManifestEntry{});
  }
  for (std::size_t k = 0; k < inputs.size(); ++k) {
    const auto& [spec, entry] = inputs[k];
    auto o = outline_of(spec, static_cast<int>(*samples));
    if (!o.ok()) return fail(o.status());
    OutlineCell c{o->curve, std::filesystem::path(spec).filename().string()};
    if (manifest) {
      c.row = index_of(styles, entry.style.empty() ? "?" : entry.style);
      c.column = index_of(functions, entry.function.empty() ? "?" : entry.function);
    } else {
      c.row = k / kColumnsPerRow;
      c.column = k % kColumnsPerRow;
    }
    cells.push_back(std::move(c));
  }
  std::ofstream out(*svg);
  out << outline_svg(cells, styles, functions);
  if (!out) return fail(Status(ErrorCode::kIoError, "cannot write '" + *svg + "'"));
  std::cerr << "wrote " << cells.size() << " outline(s) to " << *svg << '\n';
  return 0;
}

}  // namespace turnstyle::cli
