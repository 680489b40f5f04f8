// `turnstyle outline MESH... --svg FILE`: outline curves side by side, each drawn as the full
// silhouette (mirrored about its axis), in the layout of thesis Table 7.2.
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "cli.h"
#include "turnstyle/shape/outline.h"

namespace turnstyle::cli {

Result<Outline> outline_of(const std::string& spec, int samples);

/// SVG with one silhouette per curve (unit height, (radius, height) columns), labelled.
std::string outline_svg(const std::vector<Curve>& curves, const std::vector<std::string>& labels) {
  const double cell = 140, scale = 100, margin = 20;
  std::ostringstream s;
  s.precision(4);
  const double width = cell * std::max<std::size_t>(1, curves.size());
  s << R"(<svg xmlns="http://www.w3.org/2000/svg" width=")" << width << R"(" height=")" << cell + 2 * margin
    << R"(" viewBox="0 0 )" << width << ' ' << cell + 2 * margin << R"(" font-family="sans-serif" font-size="10">)" << '\n';
  for (std::size_t k = 0; k < curves.size(); ++k) {
    const double cx = cell * (static_cast<double>(k) + 0.5), base = margin + scale + 10;
    s << R"(<path fill="#d8dee9" stroke="#2e3440" stroke-width="1" d="M)";
    const Curve& c = curves[k];
    for (Eigen::Index i = 0; i < c.rows(); ++i) s << (i ? " L" : "") << cx + scale * 0.5 * c(i, 0) << ',' << base - scale * c(i, 1);
    for (Eigen::Index i = c.rows() - 1; i >= 0; --i) s << " L" << cx - scale * 0.5 * c(i, 0) << ',' << base - scale * c(i, 1);
    s << " Z\"/>\n";
    s << R"(<line stroke="#bf616a" stroke-dasharray="3,3" x1=")" << cx << "\" y1=\"" << base << "\" x2=\"" << cx
      << "\" y2=\"" << base - scale << "\"/>\n";
    s << R"(<text text-anchor="middle" x=")" << cx << "\" y=\"" << base + 18 << "\">" << labels[k] << "</text>\n";
  }
  s << "</svg>\n";
  return s.str();
}

int cmd_outline(const std::vector<std::string>& argv) {
  auto args = parse_args(argv, {"--svg", "--samples"}, {});
  if (!args.ok()) return usage_error(args.status().message());
  if (args->positional.empty()) return usage_error("outline needs at least one MESH");
  const auto svg = args->value("--svg");
  if (!svg) return usage_error("outline needs --svg FILE");
  const auto samples = count_flag(*args, "--samples", 2, kMaxOutlineSamples, 256);
  if (!samples.ok()) return usage_error(samples.status().message());
  std::vector<Curve> curves;
  std::vector<std::string> labels;
  for (const auto& spec : args->positional) {
    auto o = outline_of(spec, static_cast<int>(*samples));
    if (!o.ok()) return fail(o.status());
    curves.push_back(o->curve);
    labels.push_back(std::filesystem::path(spec).filename().string());
  }
  std::ofstream out(*svg);
  out << outline_svg(curves, labels);
  if (!out) return fail(Status(ErrorCode::kIoError, "cannot write '" + *svg + "'"));
  std::cerr << "wrote " << curves.size() << " outline(s) to " << *svg << '\n';
  return 0;
}

}  // namespace turnstyle::cli
