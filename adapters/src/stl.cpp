#include "turnstyle/io/stl.h"

#include <array>
#include <bit>
#include <cstring>
#include <map>
#include <string>

#include "byte_reader.h"
#include "mesh_builder.h"

namespace turnstyle::io {
namespace {

bool looks_binary(std::span<const std::uint8_t> bytes) {
  if (bytes.size() < 84) return false;
  std::uint32_t count = 0;
  std::memcpy(&count, bytes.data() + 80, 4);
  return 84 + 50 * static_cast<std::uint64_t>(count) == bytes.size();
}

/// Welds bit-identical corner coordinates into shared vertices.
class CornerWelder {
 public:
  explicit CornerWelder(detail::MeshBuilder& b) : builder_(b) {}
  Result<std::int64_t> vertex(const std::array<double, 3>& p) {
    // Keyed on bit patterns: NaN has no order, and bit-identical is the rule anyway.
    const std::array<std::uint64_t, 3> key{std::bit_cast<std::uint64_t>(p[0]), std::bit_cast<std::uint64_t>(p[1]),
                                           std::bit_cast<std::uint64_t>(p[2])};
    auto it = ids_.find(key);
    if (it != ids_.end()) return it->second;
    TS_RETURN_IF_ERROR(builder_.add_vertex(p[0], p[1], p[2]));
    const auto id = static_cast<std::int64_t>(builder_.num_vertices() - 1);
    ids_.emplace(key, id);
    return id;
  }

 private:
  detail::MeshBuilder& builder_;
  std::map<std::array<std::uint64_t, 3>, std::int64_t> ids_;
};

}  // namespace

Result<ImportedMesh> read_stl(std::span<const std::uint8_t> bytes, const ReadOptions& options) {
  TS_RETURN_IF_ERROR(check_limit("STL input bytes", bytes.size(), options.limits.max_input_bytes));
  ImportedMesh out;
  out.report.format = MeshFormat::kStl;
  detail::MeshBuilder builder(options.limits);
  CornerWelder weld(builder);
  const std::string_view head(reinterpret_cast<const char*>(bytes.data()), std::min<std::size_t>(bytes.size(), 5));
  if (looks_binary(bytes) || (head != "solid" && bytes.size() >= 84)) {
    detail::ByteReader r(bytes);
    std::uint32_t count = 0;
    r.skip(80);
    if (!r.read(count)) return detail::parse_error("STL", "binary header truncated");
    if (static_cast<std::uint64_t>(count) * 50 > r.remaining()) {
      return detail::parse_error("STL", "declares " + std::to_string(count) + " triangles but only " +
                                            std::to_string(r.remaining()) + " bytes follow");
    }
    TS_RETURN_IF_ERROR(check_limit("STL triangle count", count, options.limits.max_faces));
    builder.reserve(count / 2 + 3, count);
    for (std::uint32_t t = 0; t < count; ++t) {
      r.skip(12);  // normal: recomputed from the corners
      std::int64_t ids[3];
      for (auto& id : ids) {
        float xyz[3] = {0, 0, 0};
        for (float& c : xyz) r.read(c);  // in bounds: 50 × count bytes checked above
        TS_ASSIGN_OR_RETURN(id, weld.vertex({xyz[0], xyz[1], xyz[2]}));
      }
      r.skip(2);
      TS_RETURN_IF_ERROR(builder.add_triangle(ids[0], ids[1], ids[2]));
    }
    if (r.remaining()) out.report.warnings.push_back(std::to_string(r.remaining()) + " trailing bytes ignored");
    out.report.source_points = 3 * static_cast<std::int64_t>(count);
  } else {
    if (head != "solid") return detail::parse_error("STL", "neither binary (size rule) nor ASCII ('solid')");
    detail::TextReader reader(bytes);
    std::string_view line;
    std::vector<std::int64_t> facet;
    bool in_facet = false, ended = false;
    while (reader.next_line(line)) {
      std::string_view rest = line, kw;
      if (!detail::next_token(rest, kw)) continue;
      const auto where = "line " + std::to_string(reader.line_number());
      if (kw == "facet") {
        if (in_facet) return detail::parse_error("STL", where + ": facet inside facet");
        in_facet = true;
        facet.clear();
      } else if (kw == "vertex") {
        if (!in_facet) return detail::parse_error("STL", where + ": vertex outside a facet");
        std::array<double, 3> p{};
        std::string_view tok;
        for (double& c : p) {
          if (!detail::next_token(rest, tok) || !detail::parse_number(tok, c)) {
            return detail::parse_error("STL", where + ": malformed vertex");
          }
        }
        if (facet.size() == 3) return detail::parse_error("STL", where + ": facet with more than 3 vertices");
        TS_ASSIGN_OR_RETURN(auto id, weld.vertex(p));
        facet.push_back(id);
        ++out.report.source_points;
      } else if (kw == "endfacet") {
        if (!in_facet || facet.size() != 3) return detail::parse_error("STL", where + ": facet without 3 vertices");
        TS_RETURN_IF_ERROR(builder.add_triangle(facet[0], facet[1], facet[2]));
        in_facet = false;
      } else if (kw == "endsolid") {
        ended = true;
        break;
      } else if (kw != "solid" && kw != "outer" && kw != "endloop") {
        return detail::parse_error("STL", where + ": unexpected '" + std::string(kw) + "'");
      }
    }
    if (in_facet) return detail::parse_error("STL", "file ends inside a facet (truncated)");
    if (!ended) out.report.warnings.push_back("no endsolid line (truncated?)");
  }
  if (builder.num_triangles() == 0) return detail::parse_error("STL", "no triangles");
  out.mesh = builder.build();
  return out;
}

Result<std::vector<std::uint8_t>> encode_stl(const Mesh& mesh) {
  TS_RETURN_IF_ERROR(check_mesh(mesh));
  static_assert(std::endian::native == std::endian::little, "STL writer assumes a little-endian host");
  std::vector<std::uint8_t> out(84, 0);
  const char title[] = "binary STL written by turnstyle";
  std::memcpy(out.data(), title, sizeof(title) - 1);
  const auto count = static_cast<std::uint32_t>(mesh.num_faces());
  std::memcpy(out.data() + 80, &count, 4);
  const auto normals = face_normals(mesh);
  out.reserve(84 + 50 * static_cast<std::size_t>(count));
  auto put_float = [&out](double v) {
    const float f = static_cast<float>(v);
    const auto* p = reinterpret_cast<const std::uint8_t*>(&f);
    out.insert(out.end(), p, p + 4);
  };
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    for (int d = 0; d < 3; ++d) put_float(normals(f, d));
    for (int k = 0; k < 3; ++k) {
      for (int d = 0; d < 3; ++d) put_float(mesh.positions(mesh.triangles(f, k), d));
    }
    out.push_back(0);
    out.push_back(0);
  }
  return out;
}

}  // namespace turnstyle::io
