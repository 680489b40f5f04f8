#include "turnstyle/io/off.h"

#include <sstream>
#include <string>

#include "byte_reader.h"
#include "mesh_builder.h"

namespace turnstyle::io {
namespace {

/// Next non-empty, non-comment line, with any '#' comment removed.
bool content_line(detail::TextReader& r, std::string_view& line) {
  while (r.next_line(line)) {
    const auto hash = line.find('#');
    if (hash != std::string_view::npos) line = line.substr(0, hash);
    std::string_view probe = line, tok;
    if (detail::next_token(probe, tok)) return true;
  }
  return false;
}

}  // namespace

Result<ImportedMesh> read_off(std::span<const std::uint8_t> bytes, const ReadOptions& options) {
  const std::string fmt = "OFF";
  TS_RETURN_IF_ERROR(check_limit("OFF input bytes", bytes.size(), options.limits.max_input_bytes));
  detail::TextReader reader(bytes);
  std::string_view line, tok;
  if (!content_line(reader, line)) return detail::parse_error(fmt, "empty file");
  std::string_view rest = line;
  detail::next_token(rest, tok);
  bool colors = false;
  if (tok == "OFF" || tok == "COFF" || tok == "NOFF" || tok == "CNOFF" || tok == "NCOFF") {
    colors = tok.find('C') != std::string_view::npos;
    if (!detail::next_token(rest, tok)) {
      if (!content_line(reader, line)) return detail::parse_error(fmt, "missing counts line");
      rest = line;
      detail::next_token(rest, tok);
    }
  } else if (tok.size() >= 3 && tok.substr(tok.size() - 3) == "OFF") {
    return Status(ErrorCode::kUnsupported, "OFF: variant '" + std::string(tok) + "' is not supported");
  }
  std::uint64_t nv = 0, nf = 0;
  if (!detail::parse_integer(tok, nv) || !detail::next_token(rest, tok) || !detail::parse_integer(tok, nf)) {
    return detail::parse_error(fmt, "malformed counts line '" + std::string(line) + "'");
  }
  // Each vertex line needs at least 6 bytes ("0 0 0\n"), each face line at least 8.
  if (nv > reader.remaining() / 6 + 1 || nf > reader.remaining() / 8 + 1) {
    return detail::parse_error(fmt, "declares " + std::to_string(nv) + " vertices and " + std::to_string(nf) +
                                        " faces but only " + std::to_string(reader.remaining()) + " bytes follow");
  }
  TS_RETURN_IF_ERROR(check_limit("OFF vertex count", nv, options.limits.max_vertices));
  TS_RETURN_IF_ERROR(check_limit("OFF face count", nf, options.limits.max_faces));
  ImportedMesh out;
  out.report.format = MeshFormat::kOff;
  detail::MeshBuilder builder(options.limits);
  builder.reserve(nv, nf);
  for (std::uint64_t i = 0; i < nv; ++i) {
    if (!content_line(reader, line)) return detail::parse_error(fmt, "truncated: vertex " + std::to_string(i) + " missing");
    rest = line;
    double xyz[3];
    for (double& c : xyz) {
      if (!detail::next_token(rest, tok) || !detail::parse_number(tok, c)) {
        return detail::parse_error(fmt, "line " + std::to_string(reader.line_number()) + ": malformed vertex");
      }
    }
    TS_RETURN_IF_ERROR(builder.add_vertex(xyz[0], xyz[1], xyz[2]));
  }
  std::vector<std::int64_t> corners;
  for (std::uint64_t f = 0; f < nf; ++f) {
    if (!content_line(reader, line)) return detail::parse_error(fmt, "truncated: face " + std::to_string(f) + " missing");
    rest = line;
    std::uint64_t k = 0;
    if (!detail::next_token(rest, tok) || !detail::parse_integer(tok, k) || k > line.size()) {
      return detail::parse_error(fmt, "line " + std::to_string(reader.line_number()) + ": malformed face");
    }
    corners.clear();
    for (std::uint64_t j = 0; j < k; ++j) {
      std::int64_t v = 0;
      if (!detail::next_token(rest, tok) || !detail::parse_integer(tok, v)) {
        return detail::parse_error(fmt, "line " + std::to_string(reader.line_number()) + ": face has fewer indices than declared");
      }
      if (v < 0 || v >= static_cast<std::int64_t>(nv)) {
        return detail::parse_error(fmt, "line " + std::to_string(reader.line_number()) + ": vertex index " +
                                            std::to_string(v) + " out of range [0, " + std::to_string(nv) + ")");
      }
      corners.push_back(v);
    }
    Status s = builder.add_polygon(corners, out.report.polygons_triangulated);
    if (!s.ok()) return s.with_context(fmt + ": line " + std::to_string(reader.line_number()));
  }
  if (colors) out.report.warnings.push_back("vertex colours ignored");
  if (builder.num_triangles() == 0) return Status(ErrorCode::kUnsupported, "OFF: no faces");
  out.mesh = builder.build();
  out.report.source_points = out.mesh.num_vertices();
  return out;
}

Result<std::vector<std::uint8_t>> encode_off(const Mesh& mesh) {
  TS_RETURN_IF_ERROR(check_mesh(mesh));
  std::ostringstream s;
  s.precision(17);
  s << "OFF\n" << mesh.num_vertices() << ' ' << mesh.num_faces() << " 0\n";
  for (Eigen::Index i = 0; i < mesh.num_vertices(); ++i) {
    s << mesh.positions(i, 0) << ' ' << mesh.positions(i, 1) << ' ' << mesh.positions(i, 2) << '\n';
  }
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    s << "3 " << mesh.triangles(f, 0) << ' ' << mesh.triangles(f, 1) << ' ' << mesh.triangles(f, 2) << '\n';
  }
  const std::string str = s.str();
  return std::vector<std::uint8_t>(str.begin(), str.end());
}

}  // namespace turnstyle::io
