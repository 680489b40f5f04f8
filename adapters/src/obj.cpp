#include "turnstyle/io/obj.h"

#include <sstream>
#include <string>

#include "byte_reader.h"
#include "mesh_builder.h"

namespace turnstyle::io {

Result<ImportedMesh> read_obj(std::span<const std::uint8_t> bytes, const ReadOptions& options) {
  const std::string fmt = "OBJ";
  TS_RETURN_IF_ERROR(check_limit("OBJ input bytes", bytes.size(), options.limits.max_input_bytes));
  ImportedMesh out;
  out.report.format = MeshFormat::kObj;
  detail::MeshBuilder builder(options.limits);
  detail::TextReader reader(bytes);
  std::string_view line;
  std::vector<std::int64_t> corners;
  std::int64_t skipped = 0;
  struct Pending {
    std::vector<std::int64_t> corners;
    std::size_t line;
  };
  // Faces may reference vertices defined later; resolve after reading every `v`.
  std::vector<Pending> faces;
  std::size_t face_corners = 0;
  while (reader.next_line(line)) {
    std::string_view rest = line, keyword;
    if (!detail::next_token(rest, keyword) || keyword.front() == '#') continue;
    if (keyword == "v") {
      double xyz[3];
      std::string_view tok;
      for (double& c : xyz) {
        if (!detail::next_token(rest, tok) || !detail::parse_number(tok, c)) {
          return detail::parse_error(fmt, "line " + std::to_string(reader.line_number()) + ": malformed vertex");
        }
      }
      TS_RETURN_IF_ERROR(builder.add_vertex(xyz[0], xyz[1], xyz[2]));
    } else if (keyword == "f") {
      Pending p{{}, reader.line_number()};
      std::string_view tok;
      while (detail::next_token(rest, tok)) {
        const std::string_view index = tok.substr(0, tok.find('/'));
        std::int64_t i = 0;
        if (!detail::parse_integer(index, i) || i == 0) {
          return detail::parse_error(fmt, "line " + std::to_string(reader.line_number()) + ": bad face index '" +
                                              std::string(tok) + "'");
        }
        // Negative indices count back from the vertices defined so far.
        p.corners.push_back(i > 0 ? i - 1 : static_cast<std::int64_t>(builder.num_vertices()) + i);
      }
      face_corners += p.corners.size();
      if (face_corners > 3 * options.limits.max_faces) {
        return Status(ErrorCode::kLimitExceeded, "OBJ: more face corners than Limits::max_faces allows");
      }
      faces.push_back(std::move(p));
    } else {
      ++skipped;
    }
  }
  const auto n = static_cast<std::int64_t>(builder.num_vertices());
  for (const auto& p : faces) {
    for (auto c : p.corners) {
      if (c < 0 || c >= n) {
        return detail::parse_error(fmt, "line " + std::to_string(p.line) + ": face index " + std::to_string(c + 1) +
                                            " out of range [1, " + std::to_string(n) + "]");
      }
    }
    Status s = builder.add_polygon(p.corners, out.report.polygons_triangulated);
    if (!s.ok()) return s.with_context(fmt + ": line " + std::to_string(p.line));
  }
  if (builder.num_vertices() == 0) return detail::parse_error(fmt, "no vertices");
  if (builder.num_triangles() == 0) return Status(ErrorCode::kUnsupported, "OBJ: no faces (a point cloud is not a mesh)");
  if (skipped) out.report.warnings.push_back("skipped " + std::to_string(skipped) + " non-geometry lines");
  out.mesh = builder.build();
  out.report.source_points = out.mesh.num_vertices();
  return out;
}

Result<std::vector<std::uint8_t>> encode_obj(const Mesh& mesh) {
  TS_RETURN_IF_ERROR(check_mesh(mesh));
  std::ostringstream s;
  s.precision(17);
  s << "# written by turnstyle\n";
  for (Eigen::Index i = 0; i < mesh.num_vertices(); ++i) {
    s << "v " << mesh.positions(i, 0) << ' ' << mesh.positions(i, 1) << ' ' << mesh.positions(i, 2) << '\n';
  }
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    s << "f " << mesh.triangles(f, 0) + 1 << ' ' << mesh.triangles(f, 1) + 1 << ' ' << mesh.triangles(f, 2) + 1 << '\n';
  }
  const std::string str = s.str();
  return std::vector<std::uint8_t>(str.begin(), str.end());
}

}  // namespace turnstyle::io
