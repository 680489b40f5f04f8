#include "turnstyle/io/ply.h"

#include <bit>
#include <cmath>
#include <cstring>
#include <sstream>
#include <string>

#include "byte_reader.h"
#include "mesh_builder.h"

namespace turnstyle::io {
namespace {

using detail::ByteReader;
using detail::next_token;
using detail::parse_error;

enum class Encoding { kAscii, kBinaryLittle, kBinaryBig };
enum class Scalar { kInt8, kUInt8, kInt16, kUInt16, kInt32, kUInt32, kFloat32, kFloat64, kInvalid };

Scalar scalar_from_name(std::string_view s) {
  if (s == "char" || s == "int8") return Scalar::kInt8;
  if (s == "uchar" || s == "uint8") return Scalar::kUInt8;
  if (s == "short" || s == "int16") return Scalar::kInt16;
  if (s == "ushort" || s == "uint16") return Scalar::kUInt16;
  if (s == "int" || s == "int32") return Scalar::kInt32;
  if (s == "uint" || s == "uint32") return Scalar::kUInt32;
  if (s == "float" || s == "float32") return Scalar::kFloat32;
  if (s == "double" || s == "float64") return Scalar::kFloat64;
  return Scalar::kInvalid;
}

std::size_t scalar_size(Scalar s) {
  switch (s) {
    case Scalar::kInt8: case Scalar::kUInt8: return 1;
    case Scalar::kInt16: case Scalar::kUInt16: return 2;
    case Scalar::kInt32: case Scalar::kUInt32: case Scalar::kFloat32: return 4;
    case Scalar::kFloat64: return 8;
    case Scalar::kInvalid: return 0;
  }
  return 0;
}

struct Property {
  std::string name;
  Scalar type = Scalar::kInvalid;
  bool is_list = false;
  Scalar count_type = Scalar::kInvalid;
};

struct Element {
  std::string name;
  std::uint64_t count = 0;
  std::vector<Property> properties;
};

/// Reads one scalar of `type` from binary or ASCII input as a double.
class ValueSource {
 public:
  ValueSource(Encoding enc, std::span<const std::uint8_t> body) : enc_(enc), bin_(body), text_(body) {}

  bool read(Scalar type, double& out) {
    if (enc_ == Encoding::kAscii) {
      std::string_view token;
      while (!next_token(line_, token)) {
        if (!text_.next_line(line_)) return false;
      }
      return detail::parse_number(token, out);  // NaN / Inf pass: validation reports them
    }
    const bool big = enc_ == Encoding::kBinaryBig;
    switch (type) {
      case Scalar::kInt8: { std::int8_t v; if (!bin_.read(v, big)) return false; out = v; return true; }
      case Scalar::kUInt8: { std::uint8_t v; if (!bin_.read(v, big)) return false; out = v; return true; }
      case Scalar::kInt16: { std::int16_t v; if (!bin_.read(v, big)) return false; out = v; return true; }
      case Scalar::kUInt16: { std::uint16_t v; if (!bin_.read(v, big)) return false; out = v; return true; }
      case Scalar::kInt32: { std::int32_t v; if (!bin_.read(v, big)) return false; out = v; return true; }
      case Scalar::kUInt32: { std::uint32_t v; if (!bin_.read(v, big)) return false; out = v; return true; }
      case Scalar::kFloat32: { float v; if (!bin_.read(v, big)) return false; out = v; return true; }
      case Scalar::kFloat64: { double v; if (!bin_.read(v, big)) return false; out = v; return true; }
      case Scalar::kInvalid: return false;
    }
    return false;
  }
  std::size_t remaining() const { return enc_ == Encoding::kAscii ? text_.remaining() + line_.size() : bin_.remaining(); }
  std::size_t line() const { return text_.line_number(); }

 private:
  Encoding enc_;
  ByteReader bin_;
  detail::TextReader text_;
  std::string_view line_;
};

const std::string kFormat = "PLY";

/// A `property` line after its keyword: a scalar (TYPE NAME) or a list (list COUNT_TYPE TYPE NAME).
Result<Property> parse_property(std::string_view rest, std::string_view line) {
  std::string_view type, a, b;
  if (!next_token(rest, type)) return parse_error(kFormat, "malformed property line");
  Property p;
  if (type == "list") {
    if (!next_token(rest, a) || !next_token(rest, b) || !next_token(rest, type)) return parse_error(kFormat, "malformed list property");
    p.is_list = true;
    p.count_type = scalar_from_name(a);
    p.type = scalar_from_name(b);
    p.name = std::string(type);
    if (p.count_type == Scalar::kInvalid || p.count_type == Scalar::kFloat32 || p.count_type == Scalar::kFloat64) {
      return parse_error(kFormat, "list count type '" + std::string(a) + "' is not an integer type");
    }
  } else {
    if (!next_token(rest, a)) return parse_error(kFormat, "property without a name");
    p.type = scalar_from_name(type);
    p.name = std::string(a);
  }
  if (p.type == Scalar::kInvalid) return parse_error(kFormat, "unknown property type in '" + std::string(line) + "'");
  return p;
}

struct Header {
  Encoding encoding = Encoding::kAscii;
  std::vector<Element> elements;
};

/// The header from the `ply` magic line to `end_header` (at most 10000 lines); `text` is left
/// at the first byte of the body.
Result<Header> read_header(detail::TextReader& text) {
  std::string_view line;
  if (!text.next_line(line) || line != "ply") return parse_error(kFormat, "missing 'ply' magic line");
  Header h;
  bool have_format = false, have_end = false;
  while (!have_end && text.next_line(line)) {
    if (text.line_number() > 10000) return parse_error(kFormat, "header longer than 10000 lines");
    std::string_view rest = line, keyword;
    if (!next_token(rest, keyword) || keyword == "comment" || keyword == "obj_info") continue;
    if (keyword == "end_header") {
      have_end = true;
    } else if (keyword == "format") {
      std::string_view kind;
      next_token(rest, kind);
      if (kind == "ascii") h.encoding = Encoding::kAscii;
      else if (kind == "binary_little_endian") h.encoding = Encoding::kBinaryLittle;
      else if (kind == "binary_big_endian") h.encoding = Encoding::kBinaryBig;
      else return parse_error(kFormat, "unknown format '" + std::string(kind) + "'");
      have_format = true;
    } else if (keyword == "element") {
      std::string_view name, count;
      if (!next_token(rest, name) || !next_token(rest, count)) return parse_error(kFormat, "malformed element line");
      Element e;
      e.name = std::string(name);
      if (!detail::parse_integer(count, e.count)) return parse_error(kFormat, "element '" + e.name + "' has a bad count");
      h.elements.push_back(std::move(e));
    } else if (keyword == "property") {
      if (h.elements.empty()) return parse_error(kFormat, "property before any element");
      TS_ASSIGN_OR_RETURN(Property p, parse_property(rest, line));
      h.elements.back().properties.push_back(std::move(p));
    } else {
      return parse_error(kFormat, "unknown header keyword '" + std::string(keyword) + "'");
    }
  }
  if (!have_format) return parse_error(kFormat, "header has no format line");
  if (!have_end) return parse_error(kFormat, "header has no end_header (truncated?)");
  return h;
}

/// Claims against the bytes that follow: every element costs at least its fixed-size part
/// (binary) or one byte per property (ASCII).
Status check_claims(const Header& h, std::size_t body_bytes) {
  for (const auto& e : h.elements) {
    std::uint64_t min_bytes = 0;
    for (const auto& p : e.properties) {
      min_bytes += h.encoding == Encoding::kAscii ? 1 : (p.is_list ? scalar_size(p.count_type) : scalar_size(p.type));
    }
    if (min_bytes > 0 && e.count > body_bytes / min_bytes) {
      return Status(ErrorCode::kParseError, kFormat + ": element '" + e.name + "' declares " + std::to_string(e.count) + " entries but only " +
                                                std::to_string(body_bytes) + " bytes follow the header");
    }
  }
  return Status();
}

/// Where the properties a mesh needs sit in an element: x, y, z of `vertex`, the index list of `face`.
struct Columns {
  bool vertex = false, face = false;
  int x = -1, y = -1, z = -1, indices = -1;
};

Result<Columns> mesh_columns(const Element& e, const Limits& limits) {
  Columns c{e.name == "vertex", e.name == "face"};
  for (std::size_t i = 0; i < e.properties.size(); ++i) {
    const auto& p = e.properties[i];
    if (c.vertex && !p.is_list) {
      if (p.name == "x") c.x = static_cast<int>(i);
      if (p.name == "y") c.y = static_cast<int>(i);
      if (p.name == "z") c.z = static_cast<int>(i);
    }
    if (c.face && p.is_list && (p.name == "vertex_indices" || p.name == "vertex_index")) c.indices = static_cast<int>(i);
  }
  if (c.vertex) {
    if (c.x < 0 || c.y < 0 || c.z < 0) return parse_error(kFormat, "vertex element lacks x, y or z");
    TS_RETURN_IF_ERROR(check_limit("PLY vertex count", e.count, limits.max_vertices));
  }
  if (c.face) {
    if (c.indices < 0) return parse_error(kFormat, "face element has no vertex_indices list");
    TS_RETURN_IF_ERROR(check_limit("PLY face count", e.count, limits.max_faces));
  }
  return c;
}

/// Every entry of one element: vertices and faces into `builder`, other elements read past.
Status read_element(const Element& e, const Columns& c, Encoding enc, ValueSource& src, detail::MeshBuilder& builder, ImportReport& report) {
  std::vector<std::int64_t> corners;
  for (std::uint64_t row = 0; row < e.count; ++row) {
    double xyz[3] = {0, 0, 0};
    corners.clear();
    for (std::size_t i = 0; i < e.properties.size(); ++i) {
      const auto& p = e.properties[i];
      double v = 0;
      if (!p.is_list) {
        if (!src.read(p.type, v)) return parse_error(kFormat, "element '" + e.name + "' entry " + std::to_string(row) + " is truncated or malformed");
        if (static_cast<int>(i) == c.x) xyz[0] = v;
        if (static_cast<int>(i) == c.y) xyz[1] = v;
        if (static_cast<int>(i) == c.z) xyz[2] = v;
        continue;
      }
      double count = 0;
      if (!src.read(p.count_type, count) || count < 0 || count != std::floor(count)) {
        return parse_error(kFormat, "element '" + e.name + "' entry " + std::to_string(row) + " has a bad list count");
      }
      const auto n = static_cast<std::uint64_t>(count);
      if (n * std::max<std::size_t>(1, enc == Encoding::kAscii ? 1 : scalar_size(p.type)) > src.remaining()) {
        return parse_error(kFormat, "list of " + std::to_string(n) + " values in '" + e.name + "' runs past the end");
      }
      for (std::uint64_t j = 0; j < n; ++j) {
        if (!src.read(p.type, v)) return parse_error(kFormat, "list in '" + e.name + "' is truncated or malformed");
        if (static_cast<int>(i) != c.indices) continue;
        if (!(v >= 0) || v != std::floor(v) || v >= static_cast<double>(builder.num_vertices())) {
          return parse_error(kFormat, "face " + std::to_string(row) + " has vertex index " + std::to_string(static_cast<long long>(v)) +
                                          " out of range [0, " + std::to_string(builder.num_vertices()) + ")");
        }
        corners.push_back(static_cast<std::int64_t>(v));
      }
    }
    if (c.vertex) TS_RETURN_IF_ERROR(builder.add_vertex(xyz[0], xyz[1], xyz[2]));
    if (c.face) {
      Status s = builder.add_polygon(corners, report.polygons_triangulated);
      if (!s.ok()) return s.with_context(kFormat + ": face " + std::to_string(row));
    }
  }
  return Status();
}

}  // namespace

Result<ImportedMesh> read_ply(std::span<const std::uint8_t> bytes, const ReadOptions& options) {
  TS_RETURN_IF_ERROR(check_limit("PLY input bytes", bytes.size(), options.limits.max_input_bytes));
  detail::TextReader text(bytes);
  TS_ASSIGN_OR_RETURN(const Header header, read_header(text));
  TS_RETURN_IF_ERROR(check_claims(header, text.remaining()));
  ImportedMesh out;
  out.report.format = MeshFormat::kPly;
  detail::MeshBuilder builder(options.limits);
  ValueSource src(header.encoding, bytes.subspan(text.position()));
  bool have_vertices = false, have_faces = false;
  for (const auto& e : header.elements) {
    TS_ASSIGN_OR_RETURN(const Columns c, mesh_columns(e, options.limits));
    have_vertices = have_vertices || c.vertex;
    have_faces = have_faces || c.face;
    if (c.vertex || c.face) builder.reserve(c.vertex ? e.count : 0, c.face ? e.count : 0);
    TS_RETURN_IF_ERROR(read_element(e, c, header.encoding, src, builder, out.report));
    if (!c.vertex && !c.face) out.report.warnings.push_back("skipped element '" + e.name + "'");
  }
  if (!have_vertices) return parse_error(kFormat, "no vertex element");
  if (!have_faces) return Status(ErrorCode::kUnsupported, "PLY: no face element (a point cloud is not a mesh)");
  out.mesh = builder.build();
  out.report.source_points = out.mesh.num_vertices();
  return out;
}

Result<std::vector<std::uint8_t>> encode_ply(const Mesh& mesh, const WriteOptions& options) {
  TS_RETURN_IF_ERROR(check_mesh(mesh));
  std::ostringstream head;
  head << "ply\nformat " << (options.ply_ascii ? "ascii" : "binary_little_endian") << " 1.0\n"
       << "comment written by turnstyle\n"
       << "element vertex " << mesh.num_vertices() << "\nproperty double x\nproperty double y\nproperty double z\n"
       << "element face " << mesh.num_faces() << "\nproperty list uchar int vertex_indices\nend_header\n";
  std::string s = head.str();
  std::vector<std::uint8_t> out(s.begin(), s.end());
  if (options.ply_ascii) {
    std::ostringstream body;
    body.precision(17);
    for (Eigen::Index i = 0; i < mesh.num_vertices(); ++i) {
      body << mesh.positions(i, 0) << ' ' << mesh.positions(i, 1) << ' ' << mesh.positions(i, 2) << '\n';
    }
    for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
      body << "3 " << mesh.triangles(f, 0) << ' ' << mesh.triangles(f, 1) << ' ' << mesh.triangles(f, 2) << '\n';
    }
    const std::string b = body.str();
    out.insert(out.end(), b.begin(), b.end());
    return out;
  }
  auto put = [&out](const void* p, std::size_t n) {
    const auto* c = static_cast<const std::uint8_t*>(p);
    out.insert(out.end(), c, c + n);  // little-endian hosts; see static_assert below
  };
  static_assert(std::endian::native == std::endian::little, "PLY writer assumes a little-endian host");
  for (Eigen::Index i = 0; i < mesh.num_vertices(); ++i) {
    for (int d = 0; d < 3; ++d) {
      const double v = mesh.positions(i, d);
      put(&v, 8);
    }
  }
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    const std::uint8_t three = 3;
    put(&three, 1);
    for (int d = 0; d < 3; ++d) {
      const std::int32_t v = mesh.triangles(f, d);
      put(&v, 4);
    }
  }
  return out;
}

}  // namespace turnstyle::io
