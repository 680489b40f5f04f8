#include "turnstyle/io/mesh_io.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstring>
#include <string>

#include "turnstyle/io/draco.h"
#include "turnstyle/io/gltf.h"
#include "turnstyle/io/obj.h"
#include "turnstyle/io/off.h"
#include "turnstyle/io/ply.h"
#include "turnstyle/io/stl.h"

namespace turnstyle::io {
namespace {

bool starts_with(std::span<const std::uint8_t> b, std::string_view s) {
  return b.size() >= s.size() && std::memcmp(b.data(), s.data(), s.size()) == 0;
}

std::string lower_extension(std::string_view path) {
  const auto dot = path.rfind('.');
  const auto slash = path.find_last_of("/\\");
  if (dot == std::string_view::npos || (slash != std::string_view::npos && dot < slash)) return {};
  std::string ext(path.substr(dot + 1));
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

}  // namespace

const char* format_name(MeshFormat format) noexcept {
  switch (format) {
    case MeshFormat::kGlb: return "glb";
    case MeshFormat::kGltf: return "gltf";
    case MeshFormat::kDraco: return "drc";
    case MeshFormat::kPly: return "ply";
    case MeshFormat::kObj: return "obj";
    case MeshFormat::kStl: return "stl";
    case MeshFormat::kOff: return "off";
    case MeshFormat::kUnknown: break;
  }
  return "unknown";
}

MeshFormat format_from_extension(std::string_view path) noexcept {
  try {
    const std::string ext = lower_extension(path);
    if (ext == "glb") return MeshFormat::kGlb;
    if (ext == "gltf") return MeshFormat::kGltf;
    if (ext == "drc") return MeshFormat::kDraco;
    if (ext == "ply") return MeshFormat::kPly;
    if (ext == "obj") return MeshFormat::kObj;
    if (ext == "stl") return MeshFormat::kStl;
    if (ext == "off") return MeshFormat::kOff;
  } catch (...) {
  }
  return MeshFormat::kUnknown;
}

MeshFormat detect_format(std::span<const std::uint8_t> bytes, std::string_view name_hint) noexcept {
  if (starts_with(bytes, "glTF")) return MeshFormat::kGlb;
  if (starts_with(bytes, "DRACO")) return MeshFormat::kDraco;
  if (starts_with(bytes, "ply\n") || starts_with(bytes, "ply\r")) return MeshFormat::kPly;
  if (starts_with(bytes, "OFF") || starts_with(bytes, "COFF") || starts_with(bytes, "NOFF") ||
      starts_with(bytes, "CNOFF")) {
    return MeshFormat::kOff;
  }
  if (bytes.size() >= 84) {
    std::uint32_t count = 0;
    std::memcpy(&count, bytes.data() + 80, 4);
    if (84 + 50 * static_cast<std::uint64_t>(count) == bytes.size()) return MeshFormat::kStl;
  }
  // Text formats: look at the first non-blank characters.
  std::size_t i = 0;
  while (i < bytes.size() && std::isspace(bytes[i])) ++i;
  const auto rest = bytes.subspan(i);
  if (starts_with(rest, "{")) return MeshFormat::kGltf;
  if (starts_with(rest, "solid")) {
    const std::string_view head(reinterpret_cast<const char*>(rest.data()), std::min<std::size_t>(rest.size(), 1024));
    if (head.find("facet") != std::string_view::npos || head.find("endsolid") != std::string_view::npos) {
      return MeshFormat::kStl;
    }
  }
  const MeshFormat by_name = format_from_extension(name_hint);
  if (by_name != MeshFormat::kUnknown) return by_name;
  // OBJ: a line that starts with a keyword we know.
  const std::string_view head(reinterpret_cast<const char*>(rest.data()), std::min<std::size_t>(rest.size(), 4096));
  for (std::size_t line = 0; line < head.size();) {
    for (std::string_view kw : {"v ", "f ", "o ", "g ", "vn ", "vt ", "mtllib ", "usemtl "}) {
      if (head.substr(line, kw.size()) == kw) return MeshFormat::kObj;
    }
    const std::size_t next = head.find('\n', line);
    if (next == std::string_view::npos) break;
    line = next + 1;
  }
  if (starts_with(rest, "#")) return MeshFormat::kObj;
  return MeshFormat::kUnknown;
}

Result<ImportedMesh> decode_mesh(std::span<const std::uint8_t> bytes, MeshFormat format, const ReadOptions& options) {
  if (bytes.empty()) return Status(ErrorCode::kParseError, "empty input");
  TS_RETURN_IF_ERROR(check_limit("input bytes", bytes.size(), options.limits.max_input_bytes));
  if (format == MeshFormat::kUnknown) format = detect_format(bytes);
  switch (format) {
    case MeshFormat::kGlb:
    case MeshFormat::kGltf: return read_gltf(bytes, options);
    case MeshFormat::kDraco: return read_draco(bytes, options);
    case MeshFormat::kPly: return read_ply(bytes, options);
    case MeshFormat::kObj: return read_obj(bytes, options);
    case MeshFormat::kStl: return read_stl(bytes, options);
    case MeshFormat::kOff: return read_off(bytes, options);
    case MeshFormat::kUnknown: break;
  }
  return Status(ErrorCode::kUnsupported, "unrecognized mesh format (not glTF, GLB, Draco, PLY, OBJ, STL or OFF)");
}

Result<std::vector<std::uint8_t>> read_file_bytes(const std::filesystem::path& path, std::size_t max_bytes) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    return Status(ErrorCode::kNotFound, "'" + path.string() + "' is not a readable file");
  }
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) return Status(ErrorCode::kIoError, "cannot stat '" + path.string() + "'");
  TS_RETURN_IF_ERROR(check_limit("file size", size, max_bytes).with_context(path.string()));
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return Status(ErrorCode::kIoError, "cannot open '" + path.string() + "'");
  std::vector<std::uint8_t> bytes(size);
  const std::size_t got = size ? std::fread(bytes.data(), 1, size, f) : 0;
  std::fclose(f);
  if (got != size) return Status(ErrorCode::kIoError, "short read on '" + path.string() + "'");
  return bytes;
}

Status write_file_bytes(const std::filesystem::path& path, std::span<const std::uint8_t> bytes) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return Status(ErrorCode::kIoError, "cannot create '" + path.string() + "'");
  const std::size_t put = bytes.empty() ? 0 : std::fwrite(bytes.data(), 1, bytes.size(), f);
  const bool closed = std::fclose(f) == 0;
  if (put != bytes.size() || !closed) return Status(ErrorCode::kIoError, "cannot write '" + path.string() + "'");
  return Status();
}

Result<ImportedMesh> read_mesh(const std::filesystem::path& path, const ReadOptions& options) {
  TS_ASSIGN_OR_RETURN(auto bytes, read_file_bytes(path, options.limits.max_input_bytes));
  const MeshFormat format = detect_format(bytes, path.string());
  Result<ImportedMesh> r = format == MeshFormat::kGltf
                               ? read_gltf(bytes, options, path.has_parent_path() ? path.parent_path() : std::filesystem::path("."))
                               : decode_mesh(bytes, format, options);
  if (!r.ok()) return r.status().with_context(path.string());
  return r;
}

Result<std::vector<std::uint8_t>> encode_mesh(const Mesh& mesh, MeshFormat format, const WriteOptions& options) {
  switch (format) {
    case MeshFormat::kGlb: return encode_glb(mesh, options);
    case MeshFormat::kDraco: return encode_draco(mesh, options);
    case MeshFormat::kPly: return encode_ply(mesh, options);
    case MeshFormat::kObj: return encode_obj(mesh);
    case MeshFormat::kStl: return encode_stl(mesh);
    case MeshFormat::kOff: return encode_off(mesh);
    case MeshFormat::kGltf:
    case MeshFormat::kUnknown: break;
  }
  return Status(ErrorCode::kUnsupported, std::string("cannot write format '") + format_name(format) + "'");
}

Status write_mesh(const Mesh& mesh, const std::filesystem::path& path, const WriteOptions& options) {
  const MeshFormat format = format_from_extension(path.string());
  TS_ASSIGN_OR_RETURN(auto bytes, encode_mesh(mesh, format, options));
  return write_file_bytes(path, bytes);
}

}  // namespace turnstyle::io
