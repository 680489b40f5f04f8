// glTF reading: our own checks around tinygltf.
//
// Debian's tinygltf 2.7.0 is not safe on hostile input (an image from a bad bufferView reads
// out of bounds; its Draco path trusts extension indices; its default file callbacks follow
// "../" URIs). So: the GLB container is validated here before tinygltf sees it; tinygltf
// runs with images compiled out, a no-op image loader and file callbacks that allow only
// plain files in the glTF's own folder; every index and byte range we read is checked here;
// Draco payloads are decoded by turnstyle::io::decode_draco (bounded, isolated), never by
// tinygltf.
#include "turnstyle/io/gltf.h"

#include <Eigen/Geometry>
#include <cctype>
#include <cmath>
#include <cstring>
#include <set>
#include <string>

#include <nlohmann/json.hpp>
#include <tiny_gltf.h>

#include "byte_reader.h"
#include "turnstyle/io/draco.h"

namespace turnstyle::io {
namespace {

namespace fs = std::filesystem;
constexpr std::uint32_t kGlbMagic = 0x46546C67;  // "glTF"
constexpr std::uint32_t kChunkJson = 0x4E4F534A;
constexpr std::uint32_t kChunkBin = 0x004E4942;

Status gltf_error(const std::string& what) { return Status(ErrorCode::kParseError, "glTF: " + what); }

// ---------------------------------------------------------------- file access policy

struct FileAccess {
  std::optional<fs::path> folder;  // canonical; none = refuse every external URI
  std::size_t max_bytes = 0;
  std::string refusal;             // why the last request was refused
};

bool allowed_path(const std::string& requested, FileAccess& access, fs::path& resolved) {
  if (!access.folder) {
    access.refusal = "external URI refused: only data: URIs are allowed here (" + requested + ")";
    return false;
  }
  const fs::path p = fs::path(requested).lexically_normal();
  const fs::path rel = p.lexically_relative(*access.folder);
  const bool single = !rel.empty() && rel.has_filename() && rel.parent_path().empty() && rel != ".." && rel != ".";
  if (!single) {
    access.refusal = "URI '" + requested + "' leaves the glTF's folder";
    return false;
  }
  std::error_code ec;
  resolved = fs::canonical(p, ec);
  if (ec) {
    access.refusal = "URI '" + requested + "' does not name an existing file";
    return false;
  }
  if (resolved.parent_path() != *access.folder) {
    access.refusal = "URI '" + requested + "' is a link that leaves the glTF's folder";
    return false;
  }
  return true;
}

bool fs_file_exists(const std::string& path, void* user) {
  fs::path resolved;
  return allowed_path(path, *static_cast<FileAccess*>(user), resolved);
}

std::string fs_expand(const std::string& path, void*) { return path; }  // no ~ or $VAR expansion

bool fs_read(std::vector<unsigned char>* out, std::string* err, const std::string& path, void* user) {
  auto& access = *static_cast<FileAccess*>(user);
  fs::path resolved;
  if (!allowed_path(path, access, resolved)) {
    if (err) *err += access.refusal + "\n";
    return false;
  }
  std::error_code ec;
  const auto size = fs::file_size(resolved, ec);
  if (ec || size > access.max_bytes) {
    access.refusal = "external file '" + path + "' is missing or larger than Limits::max_input_bytes";
    if (err) *err += access.refusal + "\n";
    return false;
  }
  std::FILE* f = std::fopen(resolved.c_str(), "rb");
  if (!f) return false;
  out->resize(size);
  const std::size_t got = size ? std::fread(out->data(), 1, size, f) : 0;
  std::fclose(f);
  return got == size;
}

bool fs_write(std::string* err, const std::string&, const std::vector<unsigned char>&, void*) {
  if (err) *err += "writing is not allowed\n";
  return false;
}

bool ignore_image(tinygltf::Image*, const int, std::string*, std::string*, int, int, const unsigned char*, int, void*) {
  return true;  // geometry only: image bytes are never touched
}

// ---------------------------------------------------------------- GLB container

/// Checks the GLB header and chunk table against the real size before tinygltf parses it.
Status check_glb_container(std::span<const std::uint8_t> bytes) {
  detail::ByteReader r(bytes);
  std::uint32_t magic = 0, version = 0, length = 0;
  if (!r.read(magic) || !r.read(version) || !r.read(length)) return gltf_error("GLB header truncated (< 12 bytes)");
  if (magic != kGlbMagic) return gltf_error("GLB magic is not 'glTF'");
  if (version != 2) return Status(ErrorCode::kUnsupported, "glTF: GLB version " + std::to_string(version) + " (only 2)");
  if (length > bytes.size()) {
    return gltf_error("GLB header declares " + std::to_string(length) + " bytes but only " +
                      std::to_string(bytes.size()) + " are present (truncated)");
  }
  if (length < 20) return gltf_error("GLB declares a length too small for a JSON chunk");
  std::uint32_t json_len = 0, json_type = 0;
  r.read(json_len);
  r.read(json_type);
  if (json_type != kChunkJson) return gltf_error("first GLB chunk is not JSON");
  if (json_len > length - 20) {
    return gltf_error("JSON chunk declares " + std::to_string(json_len) + " bytes, beyond the GLB length");
  }
  std::uint64_t next = 20ULL + json_len;
  while (next < length) {
    if (length - next < 8) return gltf_error("GLB chunk header truncated");
    std::uint32_t len = 0, type = 0;
    std::memcpy(&len, bytes.data() + next, 4);
    std::memcpy(&type, bytes.data() + next + 4, 4);
    if (len > length - next - 8) {
      return gltf_error("GLB chunk declares " + std::to_string(len) + " bytes, beyond the GLB length");
    }
    (void)type;  // unknown chunk types are skipped, as the spec requires
    next += 8ULL + len;
  }
  return Status();
}

// ---------------------------------------------------------------- JSON pre-pass

/// Deepest [ / { nesting of a JSON text, strings skipped (nlohmann's serializer recurses).
std::size_t json_depth(std::string_view text) {
  std::size_t depth = 0, deepest = 0;
  bool in_string = false, escape = false;
  for (char c : text) {
    if (in_string) {
      if (escape) escape = false;
      else if (c == '\\') escape = true;
      else if (c == '"') in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      deepest = std::max(deepest, ++depth);
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    }
  }
  return deepest;
}

/// Geometry-only copy of the document for tinygltf: images, textures and samplers removed
/// (no image code path can run), and `indices` removed from Draco primitives (Draco carries
/// the connectivity; tinygltf 2.7 without its own Draco support rejects index accessors
/// that have no bufferView, as KHR_draco_mesh_compression requires them to be).
Result<std::string> geometry_only_json(std::string_view text) {
  constexpr std::size_t kMaxDepth = 128;
  if (json_depth(text) > kMaxDepth) return gltf_error("JSON nested deeper than " + std::to_string(kMaxDepth) + " levels");
  nlohmann::json doc = nlohmann::json::parse(text.begin(), text.end(), nullptr, false);
  if (doc.is_discarded()) return gltf_error("the JSON document is malformed");
  if (!doc.is_object()) return gltf_error("the JSON document is not an object");
  for (const char* key : {"images", "textures", "samplers"}) doc.erase(key);
  auto meshes = doc.find("meshes");
  if (meshes != doc.end() && meshes->is_array()) {
    for (auto& mesh : *meshes) {
      if (!mesh.is_object() || !mesh.contains("primitives") || !mesh["primitives"].is_array()) continue;
      for (auto& prim : mesh["primitives"]) {
        if (!prim.is_object()) continue;
        const auto ext = prim.find("extensions");
        if (ext != prim.end() && ext->is_object() && ext->contains("KHR_draco_mesh_compression")) prim.erase("indices");
      }
    }
  }
  return doc.dump();
}

/// GLB bytes with the JSON chunk replaced (the container was validated already).
std::vector<std::uint8_t> replace_json_chunk(std::span<const std::uint8_t> glb, std::string json) {
  std::uint32_t length = 0, json_len = 0;
  std::memcpy(&length, glb.data() + 8, 4);
  std::memcpy(&json_len, glb.data() + 12, 4);
  while (json.size() % 4) json.push_back(' ');
  const auto rest = glb.subspan(20 + json_len, length - 20 - json_len);
  std::vector<std::uint8_t> out;
  out.reserve(20 + json.size() + rest.size());
  auto put32 = [&out](std::uint32_t v) {
    for (int i = 0; i < 4; ++i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  };
  put32(kGlbMagic);
  put32(2);
  put32(static_cast<std::uint32_t>(20 + json.size() + rest.size()));
  put32(static_cast<std::uint32_t>(json.size()));
  put32(kChunkJson);
  out.insert(out.end(), json.begin(), json.end());
  out.insert(out.end(), rest.begin(), rest.end());
  return out;
}

// ---------------------------------------------------------------- accessors

std::size_t component_size(int type) {
  switch (type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE: case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return 1;
    case TINYGLTF_COMPONENT_TYPE_SHORT: case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return 2;
    case TINYGLTF_COMPONENT_TYPE_INT: case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: case TINYGLTF_COMPONENT_TYPE_FLOAT: return 4;
    default: return 0;
  }
}

struct AccessorView {
  const std::uint8_t* base = nullptr;
  std::size_t count = 0;
  std::size_t stride = 0;
  int component_type = 0;
  bool normalized = false;
};

/// Validates accessor `index` (type `components`) and its bufferView and buffer ranges.
Result<AccessorView> view_accessor(const tinygltf::Model& model, int index, int components, const std::string& what) {
  if (index < 0 || static_cast<std::size_t>(index) >= model.accessors.size()) {
    return gltf_error(what + " accessor " + std::to_string(index) + " does not exist");
  }
  const auto& acc = model.accessors[static_cast<std::size_t>(index)];
  const std::string name = what + " accessor " + std::to_string(index);
  if (acc.sparse.isSparse) return Status(ErrorCode::kUnsupported, "glTF: " + name + " is sparse");
  const int type_components = tinygltf::GetNumComponentsInType(static_cast<std::uint32_t>(acc.type));
  if (type_components != components) return gltf_error(name + " has the wrong type");
  const std::size_t csize = component_size(acc.componentType);
  if (csize == 0) return gltf_error(name + " has an invalid componentType");
  AccessorView v;
  v.count = acc.count;
  v.component_type = acc.componentType;
  v.normalized = acc.normalized;
  if (acc.count == 0) return v;
  if (acc.bufferView < 0 || static_cast<std::size_t>(acc.bufferView) >= model.bufferViews.size()) {
    return gltf_error(name + " has no valid bufferView");
  }
  const auto& view = model.bufferViews[static_cast<std::size_t>(acc.bufferView)];
  if (view.buffer < 0 || static_cast<std::size_t>(view.buffer) >= model.buffers.size()) {
    return gltf_error("bufferView " + std::to_string(acc.bufferView) + " names a missing buffer");
  }
  const auto& buffer = model.buffers[static_cast<std::size_t>(view.buffer)].data;
  if (view.byteOffset > buffer.size() || view.byteLength > buffer.size() - view.byteOffset) {
    return gltf_error("bufferView " + std::to_string(acc.bufferView) + " (offset " + std::to_string(view.byteOffset) +
                      ", length " + std::to_string(view.byteLength) + ") lies outside its buffer of " +
                      std::to_string(buffer.size()) + " bytes");
  }
  const std::size_t elem = csize * static_cast<std::size_t>(components);
  v.stride = view.byteStride ? view.byteStride : elem;
  if (v.stride < elem || v.stride > 252) return gltf_error(name + " has an invalid byteStride");
  // offset + (count − 1)·stride + elem ≤ view length, without overflow.
  const std::uint64_t span_needed = static_cast<std::uint64_t>(acc.count - 1);
  if (acc.byteOffset > view.byteLength || span_needed > (view.byteLength - acc.byteOffset) / v.stride ||
      span_needed * v.stride + elem > view.byteLength - acc.byteOffset) {
    return gltf_error(name + " (" + std::to_string(acc.count) + " elements) runs past its bufferView of " +
                      std::to_string(view.byteLength) + " bytes");
  }
  v.base = buffer.data() + view.byteOffset + acc.byteOffset;
  return v;
}

double read_component(const std::uint8_t* p, int type, bool normalized) {
  switch (type) {
    case TINYGLTF_COMPONENT_TYPE_FLOAT: { float f; std::memcpy(&f, p, 4); return f; }
    case TINYGLTF_COMPONENT_TYPE_BYTE: { std::int8_t x; std::memcpy(&x, p, 1); return normalized ? std::max(x / 127.0, -1.0) : x; }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: { std::uint8_t x = *p; return normalized ? x / 255.0 : x; }
    case TINYGLTF_COMPONENT_TYPE_SHORT: { std::int16_t x; std::memcpy(&x, p, 2); return normalized ? std::max(x / 32767.0, -1.0) : x; }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: { std::uint16_t x; std::memcpy(&x, p, 2); return normalized ? x / 65535.0 : x; }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: { std::uint32_t x; std::memcpy(&x, p, 4); return x; }
    case TINYGLTF_COMPONENT_TYPE_INT: { std::int32_t x; std::memcpy(&x, p, 4); return x; }
    default: return NAN;
  }
}

// ---------------------------------------------------------------- scene traversal

Eigen::Matrix4d local_transform(const tinygltf::Node& node) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  if (node.matrix.size() == 16) {
    for (int c = 0; c < 4; ++c) {
      for (int r = 0; r < 4; ++r) m(r, c) = node.matrix[static_cast<std::size_t>(4 * c + r)];
    }
    return m;
  }
  Eigen::Affine3d t = Eigen::Affine3d::Identity();
  if (node.translation.size() == 3) t.translate(Eigen::Vector3d(node.translation[0], node.translation[1], node.translation[2]));
  if (node.rotation.size() == 4) {
    Eigen::Quaterniond q(node.rotation[3], node.rotation[0], node.rotation[1], node.rotation[2]);
    if (q.norm() > 0) t.rotate(q.normalized());
  }
  if (node.scale.size() == 3) t.scale(Eigen::Vector3d(node.scale[0], node.scale[1], node.scale[2]));
  return t.matrix();
}

class SceneReader {
 public:
  SceneReader(const tinygltf::Model& model, const ReadOptions& options, ImportedMesh& out)
      : model_(model), options_(options), out_(out) {}

  Status read_scene() {
    if (model_.scenes.empty()) {
      // No scene: every mesh once, untransformed.
      out_.report.warnings.push_back("no scene: every mesh taken once without transform");
      for (std::size_t i = 0; i < model_.meshes.size(); ++i) {
        TS_RETURN_IF_ERROR(add_mesh(static_cast<int>(i), Eigen::Matrix4d::Identity()));
      }
      return Status();
    }
    const int scene = model_.defaultScene >= 0 ? model_.defaultScene : 0;
    if (static_cast<std::size_t>(scene) >= model_.scenes.size()) return gltf_error("default scene does not exist");
    for (int root : model_.scenes[static_cast<std::size_t>(scene)].nodes) {
      TS_RETURN_IF_ERROR(visit(root, Eigen::Matrix4d::Identity(), 0));
    }
    return Status();
  }

 private:
  Status visit(int index, const Eigen::Matrix4d& parent, std::size_t depth) {
    if (index < 0 || static_cast<std::size_t>(index) >= model_.nodes.size()) {
      return gltf_error("node " + std::to_string(index) + " does not exist");
    }
    if (depth > options_.limits.max_gltf_node_depth) return gltf_error("node hierarchy deeper than the limit");
    if (!visited_.insert(index).second) return gltf_error("node " + std::to_string(index) + " has two parents or is in a cycle");
    const auto& node = model_.nodes[static_cast<std::size_t>(index)];
    const Eigen::Matrix4d world = parent * local_transform(node);
    if (node.mesh >= 0) TS_RETURN_IF_ERROR(add_mesh(node.mesh, world));
    for (int child : node.children) TS_RETURN_IF_ERROR(visit(child, world, depth + 1));
    return Status();
  }

  Status add_mesh(int index, const Eigen::Matrix4d& world) {
    if (static_cast<std::size_t>(index) >= model_.meshes.size()) {
      return gltf_error("mesh " + std::to_string(index) + " does not exist");
    }
    ++out_.report.meshes;
    const auto& mesh = model_.meshes[static_cast<std::size_t>(index)];
    for (std::size_t p = 0; p < mesh.primitives.size(); ++p) {
      if (++out_.report.primitives > static_cast<std::int64_t>(options_.limits.max_gltf_primitives)) {
        return Status(ErrorCode::kLimitExceeded, "glTF: more primitive instances than Limits::max_gltf_primitives");
      }
      Status s = add_primitive(mesh.primitives[p], world);
      if (!s.ok()) return s.with_context("mesh " + std::to_string(index) + " primitive " + std::to_string(p));
    }
    return Status();
  }

  Status add_primitive(const tinygltf::Primitive& prim, const Eigen::Matrix4d& world) {
    const int mode = prim.mode < 0 ? TINYGLTF_MODE_TRIANGLES : prim.mode;
    if (mode != TINYGLTF_MODE_TRIANGLES && mode != TINYGLTF_MODE_TRIANGLE_STRIP && mode != TINYGLTF_MODE_TRIANGLE_FAN) {
      out_.report.warnings.push_back("skipped a primitive of mode " + std::to_string(mode) + " (not triangles)");
      return Status();
    }
    Mesh part;
    const auto draco = prim.extensions.find("KHR_draco_mesh_compression");
    if (draco != prim.extensions.end()) {
      TS_ASSIGN_OR_RETURN(part, decode_draco_primitive(draco->second));
    } else {
      TS_ASSIGN_OR_RETURN(part, read_plain_primitive(prim, mode));
    }
    if (part.num_vertices() == 0) return Status();
    // Positions to world space; a mirroring transform reverses the winding (glTF 2.0 §3.7.4).
    const Eigen::Matrix3d linear = world.topLeftCorner<3, 3>();
    const Eigen::Vector3d shift = world.topRightCorner<3, 1>();
    for (Eigen::Index i = 0; i < part.num_vertices(); ++i) {
      part.positions.row(i) = (linear * part.positions.row(i).transpose() + shift).transpose();
    }
    if (linear.determinant() < 0) part.triangles.col(1).swap(part.triangles.col(2));
    if (static_cast<std::size_t>(merged_.num_faces() + part.num_faces()) > options_.limits.max_faces ||
        static_cast<std::size_t>(merged_.num_vertices() + part.num_vertices()) > options_.limits.max_vertices) {
      return Status(ErrorCode::kLimitExceeded, "glTF: merged scene exceeds Limits::max_faces or max_vertices");
    }
    merged_ = merged_.num_vertices() == 0 ? std::move(part) : concatenate(merged_, part);
    return Status();
  }

  Result<Mesh> decode_draco_primitive(const tinygltf::Value& ext) {
    if (!ext.IsObject()) return gltf_error("KHR_draco_mesh_compression is not an object");
    const tinygltf::Value& bv = ext.Get("bufferView");
    const tinygltf::Value& attributes = ext.Get("attributes");
    if (!bv.IsNumber() || !attributes.IsObject()) return gltf_error("KHR_draco_mesh_compression lacks bufferView or attributes");
    const tinygltf::Value& pos = attributes.Get("POSITION");
    if (!pos.IsNumber()) return gltf_error("KHR_draco_mesh_compression has no POSITION attribute id");
    const double view_index = bv.GetNumberAsDouble();
    const double pos_id = pos.GetNumberAsDouble();
    if (!(view_index >= 0) || view_index != std::floor(view_index) || view_index >= static_cast<double>(model_.bufferViews.size())) {
      return gltf_error("KHR_draco_mesh_compression bufferView does not exist");
    }
    if (!(pos_id >= 0) || pos_id != std::floor(pos_id) || pos_id > 1e9) return gltf_error("bad Draco POSITION attribute id");
    const auto& view = model_.bufferViews[static_cast<std::size_t>(view_index)];
    if (view.buffer < 0 || static_cast<std::size_t>(view.buffer) >= model_.buffers.size()) {
      return gltf_error("Draco bufferView names a missing buffer");
    }
    const auto& buffer = model_.buffers[static_cast<std::size_t>(view.buffer)].data;
    if (view.byteOffset > buffer.size() || view.byteLength > buffer.size() - view.byteOffset) {
      return gltf_error("Draco bufferView lies outside its buffer");
    }
    const std::span<const std::uint8_t> slice(buffer.data() + view.byteOffset, view.byteLength);
    TS_ASSIGN_OR_RETURN(DracoMesh d, decode_draco(slice, options_, static_cast<int>(pos_id)));
    out_.report.source_points += d.points;
    return std::move(d.mesh);
  }

  Result<Mesh> read_plain_primitive(const tinygltf::Primitive& prim, int mode) {
    const auto it = prim.attributes.find("POSITION");
    if (it == prim.attributes.end()) {
      out_.report.warnings.push_back("skipped a primitive without POSITION");
      return Mesh{};
    }
    TS_ASSIGN_OR_RETURN(AccessorView pos, view_accessor(model_, it->second, 3, "POSITION"));
    TS_RETURN_IF_ERROR(check_limit("glTF POSITION count", pos.count, options_.limits.max_vertices));
    Mesh part;
    part.positions.resize(static_cast<Eigen::Index>(pos.count), 3);
    const std::size_t cs = component_size(pos.component_type);
    for (std::size_t i = 0; i < pos.count; ++i) {
      for (int d = 0; d < 3; ++d) {
        part.positions(static_cast<Eigen::Index>(i), d) =
            read_component(pos.base + i * pos.stride + static_cast<std::size_t>(d) * cs, pos.component_type, pos.normalized);
      }
    }
    out_.report.source_points += static_cast<std::int64_t>(pos.count);
    std::vector<std::uint32_t> idx;
    if (prim.indices >= 0) {
      TS_ASSIGN_OR_RETURN(AccessorView iv, view_accessor(model_, prim.indices, 1, "indices"));
      if (iv.component_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
          iv.component_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
          iv.component_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT) {
        return gltf_error("indices must be unsigned integers");
      }
      TS_RETURN_IF_ERROR(check_limit("glTF index count", iv.count, 3 * options_.limits.max_faces));
      idx.resize(iv.count);
      for (std::size_t i = 0; i < iv.count; ++i) {
        const double v = read_component(iv.base + i * iv.stride, iv.component_type, false);
        if (v >= static_cast<double>(pos.count)) {
          return gltf_error("index " + std::to_string(static_cast<std::uint64_t>(v)) + " at position " + std::to_string(i) +
                            " is out of range for " + std::to_string(pos.count) + " vertices");
        }
        idx[i] = static_cast<std::uint32_t>(v);
      }
    } else {
      TS_RETURN_IF_ERROR(check_limit("glTF vertex count", pos.count, 3 * options_.limits.max_faces));
      idx.resize(pos.count);
      for (std::size_t i = 0; i < pos.count; ++i) idx[i] = static_cast<std::uint32_t>(i);
    }
    std::vector<std::array<std::int32_t, 3>> tris;
    if (mode == TINYGLTF_MODE_TRIANGLES) {
      if (idx.size() % 3 != 0) out_.report.warnings.push_back("index count not a multiple of 3: trailing indices ignored");
      for (std::size_t i = 0; i + 2 < idx.size(); i += 3) {
        tris.push_back({static_cast<std::int32_t>(idx[i]), static_cast<std::int32_t>(idx[i + 1]), static_cast<std::int32_t>(idx[i + 2])});
      }
    } else {
      ++out_.report.polygons_triangulated;
      std::int64_t restarts = 0;
      for (std::size_t i = 0; i + 2 < idx.size(); ++i) {
        std::array<std::int32_t, 3> t;
        if (mode == TINYGLTF_MODE_TRIANGLE_FAN) {
          t = {static_cast<std::int32_t>(idx[0]), static_cast<std::int32_t>(idx[i + 1]), static_cast<std::int32_t>(idx[i + 2])};
        } else if (i % 2 == 0) {
          t = {static_cast<std::int32_t>(idx[i]), static_cast<std::int32_t>(idx[i + 1]), static_cast<std::int32_t>(idx[i + 2])};
        } else {
          t = {static_cast<std::int32_t>(idx[i + 1]), static_cast<std::int32_t>(idx[i]), static_cast<std::int32_t>(idx[i + 2])};
        }
        if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) {
          ++restarts;  // degenerate joins between strips
          continue;
        }
        tris.push_back(t);
      }
      if (restarts) out_.report.warnings.push_back("dropped " + std::to_string(restarts) + " degenerate strip/fan joins");
    }
    part.triangles.resize(static_cast<Eigen::Index>(tris.size()), 3);
    for (std::size_t f = 0; f < tris.size(); ++f) {
      for (int k = 0; k < 3; ++k) part.triangles(static_cast<Eigen::Index>(f), k) = tris[f][k];
    }
    return part;
  }

 public:
  Mesh merged_;

 private:
  const tinygltf::Model& model_;
  const ReadOptions& options_;
  ImportedMesh& out_;
  std::set<int> visited_;
};

}  // namespace

Result<ImportedMesh> read_gltf(std::span<const std::uint8_t> bytes, const ReadOptions& options,
                               const std::optional<std::filesystem::path>& base_folder) {
  TS_RETURN_IF_ERROR(check_limit("glTF input bytes", bytes.size(), options.limits.max_input_bytes));
  if (bytes.empty()) return gltf_error("empty input");
  const bool binary = bytes.size() >= 4 && std::memcmp(bytes.data(), "glTF", 4) == 0;
  if (binary) {
    TS_RETURN_IF_ERROR(check_glb_container(bytes));
  } else {
    std::size_t i = 0;
    while (i < bytes.size() && std::isspace(bytes[i])) ++i;
    if (i == bytes.size() || bytes[i] != '{') return gltf_error("neither GLB (magic 'glTF') nor glTF JSON (an object)");
  }

  FileAccess access;
  access.max_bytes = options.limits.max_input_bytes;
  if (base_folder && !binary) {
    std::error_code ec;
    access.folder = fs::canonical(*base_folder, ec);
    if (ec) return Status(ErrorCode::kNotFound, "glTF: folder '" + base_folder->string() + "' does not exist");
  }
  tinygltf::TinyGLTF loader;
  loader.SetFsCallbacks(tinygltf::FsCallbacks{&fs_file_exists, &fs_expand, &fs_read, &fs_write, &access});
  loader.SetImageLoader(&ignore_image, nullptr);
  loader.SetStoreOriginalJSONForExtrasAndExtensions(false);
  tinygltf::Model model;
  std::string err, warn;
  bool ok = false;
  try {
    std::string_view text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
    if (binary) {
      std::uint32_t json_len = 0;
      std::memcpy(&json_len, bytes.data() + 12, 4);
      text = text.substr(20, json_len);
    }
    TS_ASSIGN_OR_RETURN(std::string json, geometry_only_json(text));
    if (binary) {
      const std::vector<std::uint8_t> glb = replace_json_chunk(bytes, std::move(json));
      ok = loader.LoadBinaryFromMemory(&model, &err, &warn, glb.data(), static_cast<unsigned int>(glb.size()), "");
    } else {
      ok = loader.LoadASCIIFromString(&model, &err, &warn, json.data(), static_cast<unsigned int>(json.size()),
                                      access.folder ? access.folder->string() : "");
    }
  } catch (const std::bad_alloc&) {
    return Status(ErrorCode::kLimitExceeded, "glTF: out of memory while parsing");
  } catch (const std::exception& e) {
    return gltf_error(std::string("parser threw: ") + e.what());
  }
  if (!ok) {
    if (!access.refusal.empty()) return Status(ErrorCode::kInvalidArgument, "glTF: " + access.refusal);
    while (!err.empty() && (err.back() == '\n' || err.back() == ' ')) err.pop_back();
    return gltf_error(err.empty() ? "tinygltf could not parse the document" : err);
  }
  ImportedMesh out;
  out.report.format = binary ? MeshFormat::kGlb : MeshFormat::kGltf;
  if (!warn.empty()) out.report.warnings.push_back(warn);
  SceneReader reader(model, options, out);
  TS_RETURN_IF_ERROR(reader.read_scene());
  if (reader.merged_.num_faces() == 0) {
    return Status(ErrorCode::kUnsupported, "glTF: the scene holds no triangles");
  }
  out.mesh = std::move(reader.merged_);
  return out;
}

// ---------------------------------------------------------------- writer

Result<std::vector<std::uint8_t>> encode_glb(const Mesh& mesh, const WriteOptions& options, const GlbOverlay& overlay) {
  TS_RETURN_IF_ERROR(check_mesh(mesh));
  const bool colors = overlay.vertex_colors.rows() > 0;
  if (colors && overlay.vertex_colors.rows() != mesh.num_vertices()) {
    return Status(ErrorCode::kInvalidArgument, "GLB: vertex_colors must have one row per vertex");
  }
  if (colors && options.draco) {
    return Status(ErrorCode::kInvalidArgument, "GLB: vertex colours are written only without Draco");
  }
  for (Eigen::Index s = 0; s < overlay.line_segments.rows(); ++s) {
    for (int k = 0; k < 2; ++k) {
      if (overlay.line_segments(s, k) < 0 || overlay.line_segments(s, k) >= overlay.line_points.rows()) {
        return Status(ErrorCode::kInvalidArgument, "GLB: line segment index out of range");
      }
    }
  }
  using nlohmann::json;
  std::vector<std::uint8_t> bin;
  json views = json::array(), accessors = json::array();
  auto add_view = [&](const void* data, std::size_t n, int target) {
    while (bin.size() % 4) bin.push_back(0);
    const std::size_t offset = bin.size();
    const auto* p = static_cast<const std::uint8_t*>(data);
    bin.insert(bin.end(), p, p + n);
    json v = {{"buffer", 0}, {"byteOffset", offset}, {"byteLength", n}};
    if (target) v["target"] = target;
    views.push_back(v);
    return static_cast<int>(views.size() - 1);
  };
  auto vec3_accessor = [&](const Eigen::Matrix<double, Eigen::Dynamic, 3>& p, bool with_view) {
    std::vector<float> data(static_cast<std::size_t>(3 * p.rows()));
    Eigen::Vector3d lo = p.colwise().minCoeff().transpose(), hi = p.colwise().maxCoeff().transpose();
    for (Eigen::Index i = 0; i < p.rows(); ++i) {
      for (int d = 0; d < 3; ++d) data[static_cast<std::size_t>(3 * i + d)] = static_cast<float>(p(i, d));
    }
    json a = {{"componentType", TINYGLTF_COMPONENT_TYPE_FLOAT}, {"count", p.rows()}, {"type", "VEC3"},
              {"min", {static_cast<float>(lo.x()), static_cast<float>(lo.y()), static_cast<float>(lo.z())}},
              {"max", {static_cast<float>(hi.x()), static_cast<float>(hi.y()), static_cast<float>(hi.z())}}};
    if (with_view) a["bufferView"] = add_view(data.data(), data.size() * 4, TINYGLTF_TARGET_ARRAY_BUFFER);
    accessors.push_back(a);
    return static_cast<int>(accessors.size() - 1);
  };
  auto index_accessor = [&](const std::int32_t* data, std::size_t n, bool with_view) {
    json a = {{"componentType", TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT}, {"count", n}, {"type", "SCALAR"}};
    if (with_view) a["bufferView"] = add_view(data, n * 4, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
    accessors.push_back(a);
    return static_cast<int>(accessors.size() - 1);
  };

  // Row-major index copies (Eigen stores columns).
  std::vector<std::int32_t> tri(static_cast<std::size_t>(3 * mesh.num_faces()));
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    for (int k = 0; k < 3; ++k) tri[static_cast<std::size_t>(3 * f + k)] = mesh.triangles(f, k);
  }
  json primitive = {{"mode", TINYGLTF_MODE_TRIANGLES}};
  json extensions_used = json::array();
  if (options.draco) {
    TS_ASSIGN_OR_RETURN(auto drc, encode_draco(mesh, options));
    const int view = add_view(drc.data(), drc.size(), 0);
    primitive["attributes"] = {{"POSITION", vec3_accessor(mesh.positions, false)}};
    primitive["indices"] = index_accessor(tri.data(), tri.size(), false);
    // encode_draco stores POSITION as its first attribute, whose unique id is 0.
    primitive["extensions"] = {{"KHR_draco_mesh_compression", {{"bufferView", view}, {"attributes", {{"POSITION", 0}}}}}};
    extensions_used.push_back("KHR_draco_mesh_compression");
  } else {
    primitive["attributes"] = {{"POSITION", vec3_accessor(mesh.positions, true)}};
    if (colors) {
      std::vector<float> c(static_cast<std::size_t>(3 * mesh.num_vertices()));
      for (Eigen::Index i = 0; i < mesh.num_vertices(); ++i) {
        for (int d = 0; d < 3; ++d) c[static_cast<std::size_t>(3 * i + d)] = std::clamp(overlay.vertex_colors(i, d), 0.0f, 1.0f);
      }
      accessors.push_back({{"componentType", TINYGLTF_COMPONENT_TYPE_FLOAT}, {"count", mesh.num_vertices()}, {"type", "VEC3"},
                           {"bufferView", add_view(c.data(), c.size() * 4, TINYGLTF_TARGET_ARRAY_BUFFER)}});
      primitive["attributes"]["COLOR_0"] = static_cast<int>(accessors.size() - 1);
    }
    primitive["indices"] = index_accessor(tri.data(), tri.size(), true);
  }
  json primitives = json::array({primitive});
  if (overlay.line_segments.rows() > 0) {
    std::vector<std::int32_t> seg(static_cast<std::size_t>(2 * overlay.line_segments.rows()));
    for (Eigen::Index s = 0; s < overlay.line_segments.rows(); ++s) {
      for (int k = 0; k < 2; ++k) seg[static_cast<std::size_t>(2 * s + k)] = overlay.line_segments(s, k);
    }
    json lines = {{"mode", TINYGLTF_MODE_LINE}};
    lines["attributes"] = {{"POSITION", vec3_accessor(overlay.line_points, true)}};
    lines["indices"] = index_accessor(seg.data(), seg.size(), true);
    primitives.push_back(lines);
  }
  while (bin.size() % 4) bin.push_back(0);
  json doc = {{"asset", {{"version", "2.0"}, {"generator", "turnstyle"}}},
              {"scene", 0},
              {"scenes", {{{"nodes", {0}}}}},
              {"nodes", {{{"mesh", 0}}}},
              {"meshes", {{{"primitives", primitives}}}},
              {"accessors", accessors},
              {"bufferViews", views},
              {"buffers", {{{"byteLength", bin.size()}}}}};
  if (!extensions_used.empty()) {
    doc["extensionsUsed"] = extensions_used;
    doc["extensionsRequired"] = extensions_used;
  }
  std::string text = doc.dump();
  while (text.size() % 4) text.push_back(' ');
  std::vector<std::uint8_t> out;
  auto put32 = [&out](std::uint32_t v) {
    for (int i = 0; i < 4; ++i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  };
  const std::size_t total = 12 + 8 + text.size() + 8 + bin.size();
  if (total > 0xFFFFFFFFULL) return Status(ErrorCode::kLimitExceeded, "GLB: output larger than 4 GiB");
  put32(kGlbMagic);
  put32(2);
  put32(static_cast<std::uint32_t>(total));
  put32(static_cast<std::uint32_t>(text.size()));
  put32(kChunkJson);
  out.insert(out.end(), text.begin(), text.end());
  put32(static_cast<std::uint32_t>(bin.size()));
  put32(kChunkBin);
  out.insert(out.end(), bin.begin(), bin.end());
  return out;
}

}  // namespace turnstyle::io
