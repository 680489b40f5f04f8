#include <doctest/doctest.h>

#include <filesystem>

#include "turnstyle/io/draco.h"
#include "turnstyle/io/gltf.h"
#include "turnstyle/io/mesh_io.h"
#include "turnstyle/io/ply.h"
#include "turnstyle/io/stl.h"
#include "turnstyle/mesh/repair.h"
#include "turnstyle/mesh/validate.h"
#include "turnstyle/synth/synthetic.h"

using namespace turnstyle;

namespace {

struct Named {
  const char* name;
  Mesh mesh;
};

std::vector<Named> meshes() {
  return {{"icosphere", synth::transform_mesh(synth::icosphere(3), synth::random_similarity(1))},
          {"torus", synth::uv_torus(1, 0.3, 32, 12)},
          {"genus2", synth::genus_surface(2, 0.08)},
          {"rectangle", synth::rectangle(2, 1, 10, 5)}};
}

/// Largest distance from a vertex of `b` to the nearest vertex of `a` (brute force).
double one_sided_distance(const Mesh& a, const Mesh& b) {
  double worst = 0;
  for (Eigen::Index i = 0; i < b.num_vertices(); ++i) {
    worst = std::max(worst, (a.positions.rowwise() - b.positions.row(i)).rowwise().norm().minCoeff());
  }
  return worst;
}

void check_same_topology(const Mesh& original, const Mesh& decoded) {
  const auto a = validate_mesh(original), b = validate_mesh(decoded);
  CHECK(b.num_faces == a.num_faces);
  REQUIRE(b.components.size() == a.components.size());
  CHECK(b.components[0].genus == a.components[0].genus);
  CHECK(b.boundary_loops == a.boundary_loops);
  CHECK(b.surface_area == doctest::Approx(a.surface_area).epsilon(1e-3));
}

}  // namespace

TEST_CASE("exact round trips: PLY (binary and ASCII), OBJ, OFF keep every bit") {
  for (const auto& [name_binding, mesh] : meshes()) {
    const auto name = name_binding;  // clang 14 cannot capture a structured binding (CAPTURE is a lambda)
    CAPTURE(name);
    io::WriteOptions ascii;
    ascii.ply_ascii = true;
    for (auto [format, options] : {std::pair{io::MeshFormat::kPly, io::WriteOptions{}}, std::pair{io::MeshFormat::kPly, ascii},
                                   std::pair{io::MeshFormat::kObj, io::WriteOptions{}}, std::pair{io::MeshFormat::kOff, io::WriteOptions{}}}) {
      auto bytes = io::encode_mesh(mesh, format, options);
      REQUIRE(bytes.ok());
      CHECK(io::detect_format(*bytes) == format);
      auto back = io::decode_mesh(*bytes);
      REQUIRE(back.ok());
      CHECK(back->report.format == format);
      CHECK(back->mesh.positions == mesh.positions);
      CHECK(back->mesh.triangles == mesh.triangles);
    }
  }
}

TEST_CASE("GLB and STL round trips keep positions to float precision") {
  for (const auto& [name_binding, mesh] : meshes()) {
    const auto name = name_binding;  // clang 14 cannot capture a structured binding (CAPTURE is a lambda)
    CAPTURE(name);
    auto glb = io::encode_glb(mesh);
    REQUIRE(glb.ok());
    auto back = io::decode_mesh(*glb);
    REQUIRE(back.ok());
    CHECK(back->report.format == io::MeshFormat::kGlb);
    CHECK(back->mesh.triangles == mesh.triangles);
    CHECK((back->mesh.positions - mesh.positions).cwiseAbs().maxCoeff() < 1e-6 * (1 + mesh.positions.cwiseAbs().maxCoeff()));

    auto stl = io::encode_stl(mesh);
    REQUIRE(stl.ok());
    auto s = io::decode_mesh(*stl);
    REQUIRE(s.ok());
    CHECK(s->report.format == io::MeshFormat::kStl);
    CHECK(s->report.source_points == 3 * mesh.num_faces());
    CHECK(s->mesh.num_vertices() == mesh.num_vertices());  // corners welded back
    for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
      for (int k = 0; k < 3; ++k) {
        REQUIRE((s->mesh.positions.row(s->mesh.triangles(f, k)) - mesh.positions.row(mesh.triangles(f, k))).norm() < 1e-5);
      }
    }
  }
}

TEST_CASE("Draco round trips (raw edgebreaker, raw sequential, Draco GLB) stay within quantization tolerance") {
  for (const auto& [name_binding, mesh] : meshes()) {
    const auto name = name_binding;  // clang 14 cannot capture a structured binding (CAPTURE is a lambda)
    CAPTURE(name);
    const double tolerance = bounding_box(mesh).diagonal() / (1 << 14);
    for (int variant = 0; variant < 3; ++variant) {
      CAPTURE(variant);
      io::WriteOptions o;
      o.draco_position_bits = 14;
      o.draco_edgebreaker = variant != 1;
      o.draco = true;
      auto bytes = variant == 2 ? io::encode_glb(mesh, o) : io::encode_draco(mesh, o);
      REQUIRE(bytes.ok());
      auto back = io::decode_mesh(*bytes);
      REQUIRE(back.ok());
      CHECK(back->report.format == (variant == 2 ? io::MeshFormat::kGlb : io::MeshFormat::kDraco));
      CHECK(one_sided_distance(mesh, back->mesh) < tolerance);
      CHECK(one_sided_distance(back->mesh, mesh) < tolerance);
      check_same_topology(mesh, back->mesh);
    }
  }
}

TEST_CASE("read_mesh and write_mesh pick the format from the path, and detection does not trust it") {
  const auto dir = std::filesystem::temp_directory_path() / "turnstyle_roundtrip";
  std::filesystem::create_directories(dir);
  const Mesh mesh = synth::icosphere(2);
  for (const char* ext : {".glb", ".drc", ".ply", ".obj", ".stl", ".off"}) {
    CAPTURE(ext);
    const auto path = dir / (std::string("mesh") + ext);
    REQUIRE(io::write_mesh(mesh, path).ok());
    auto back = io::read_mesh(path);
    REQUIRE(back.ok());
    CHECK(back->mesh.num_faces() == mesh.num_faces());
    // The same bytes under a misleading name still decode by their content.
    const auto wrong = dir / (std::string("mesh") + ext + ".obj");
    std::filesystem::copy_file(path, wrong, std::filesystem::copy_options::overwrite_existing);
    auto again = io::read_mesh(wrong);
    REQUIRE(again.ok());
    CHECK(again->mesh.num_faces() == mesh.num_faces());
  }
  CHECK(io::write_mesh(mesh, dir / "mesh.xyz").code() == ErrorCode::kUnsupported);
  CHECK(io::read_mesh(dir / "absent.glb").status().code() == ErrorCode::kNotFound);
  std::filesystem::remove_all(dir);
}

TEST_CASE("debug GLB with vertex colours and skeleton lines reads back as the mesh") {
  const Mesh mesh = synth::icosphere(2);
  io::GlbOverlay overlay;
  overlay.vertex_colors = Eigen::Matrix<float, Eigen::Dynamic, 3>::Constant(mesh.num_vertices(), 3, 0.5f);
  overlay.line_points.resize(3, 3);
  overlay.line_points << 0, 0, 0, 0, 0, 1, 0, 1, 1;
  overlay.line_segments.resize(2, 2);
  overlay.line_segments << 0, 1, 1, 2;
  auto glb = io::encode_glb(mesh, {}, overlay);
  REQUIRE(glb.ok());
  auto back = io::decode_mesh(*glb);
  REQUIRE(back.ok());
  CHECK(back->mesh.num_faces() == mesh.num_faces());
  CHECK(back->report.primitives == 2);
  REQUIRE_FALSE(back->report.warnings.empty());
  CHECK(back->report.warnings[0].find("mode 1") != std::string::npos);
  overlay.line_segments(0, 1) = 7;
  CHECK(io::encode_glb(mesh, {}, overlay).status().code() == ErrorCode::kInvalidArgument);
  Mesh bad = mesh;
  bad.triangles(0, 0) = -1;
  CHECK_FALSE(io::encode_glb(bad).ok());
  CHECK_FALSE(io::encode_ply(bad).ok());
  CHECK_FALSE(io::encode_draco(Mesh{}).ok());
}

TEST_CASE("format names and detection of every format") {
  CHECK(std::string(io::format_name(io::MeshFormat::kDraco)) == "drc");
  CHECK(io::format_from_extension("a/b/Scan.GLB") == io::MeshFormat::kGlb);
  CHECK(io::format_from_extension("noext") == io::MeshFormat::kUnknown);
  const std::string obj = "# comment\nv 0 0 0\n";
  CHECK(io::detect_format({reinterpret_cast<const std::uint8_t*>(obj.data()), obj.size()}) == io::MeshFormat::kObj);
  const std::string stl = "solid x\n facet normal 0 0 1\n";
  CHECK(io::detect_format({reinterpret_cast<const std::uint8_t*>(stl.data()), stl.size()}) == io::MeshFormat::kStl);
  const std::string junk = "hello world";
  CHECK(io::detect_format({reinterpret_cast<const std::uint8_t*>(junk.data()), junk.size()}) == io::MeshFormat::kUnknown);
  CHECK(io::decode_mesh({reinterpret_cast<const std::uint8_t*>(junk.data()), junk.size()}).status().code() ==
        ErrorCode::kUnsupported);
}
