// Files written by tools we did not write: google/draco's own test data (tests/fixtures/draco, copied from the shared test data)
// and the glTF-Transform + draco3d fixtures of tests/fixtures (see make_fixtures.sh).
#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "turnstyle/io/mesh_io.h"
#include "turnstyle/mesh/repair.h"
#include "turnstyle/mesh/validate.h"

using namespace turnstyle;
namespace fs = std::filesystem;

namespace {
const fs::path kDraco = fs::path(TURNSTYLE_FIXTURES_DIR) / "draco";
const fs::path kFixtures = TURNSTYLE_FIXTURES_DIR;
}  // namespace

TEST_CASE("google/draco test files decode to the point and face counts of their README") {
  struct Expect {
    const char* file;
    std::int64_t points, faces;
  };
  const Expect table[] = {
      {"bunny_gltf.drc", 34834, 69451},
      {"car.drc", 1856, 1744},
      {"cube_att.drc", 24, 12},
      {"octagon_preserved.drc", 16, 6},
      {"test_nm.obj.edgebreaker.0.10.0.drc", 99, 170},
      {"test_nm.obj.edgebreaker.0.9.1.drc", 99, 170},
      {"test_nm.obj.edgebreaker.1.0.0.drc", 99, 170},
      {"test_nm.obj.edgebreaker.1.1.0.drc", 99, 170},
      {"test_nm.obj.edgebreaker.cl10.2.2.drc", 99, 170},
      {"test_nm.obj.edgebreaker.cl4.2.2.drc", 99, 170},
      {"test_nm.obj.sequential.0.10.0.drc", 97, 170},
      {"test_nm.obj.sequential.0.9.1.drc", 97, 170},
      {"test_nm.obj.sequential.1.0.0.drc", 97, 170},
      {"test_nm.obj.sequential.1.1.0.drc", 97, 170},
      {"test_nm.obj.sequential.cl3.2.2.drc", 97, 170},
      {"test_nm_quant.0.9.0.drc", 99, 170},
  };
  std::int64_t welded_test_nm = -1;
  for (const auto& e : table) {
    CAPTURE(e.file);
    auto m = io::read_mesh(kDraco / e.file);
    REQUIRE(m.ok());
    CHECK(m->report.format == io::MeshFormat::kDraco);
    CHECK(m->report.source_points == e.points);
    CHECK(m->mesh.num_faces() == e.faces);
    CHECK(m->mesh.num_vertices() <= e.points);
    if (std::string(e.file).rfind("test_nm.obj", 0) == 0) {
      // Every bitstream version holds the same mesh: equal vertex counts once welded by position.
      auto w = repair_mesh(m->mesh, RepairOptions{.drop_degenerate_faces = false, .drop_duplicate_faces = false,
                                                  .orient_consistently = false});
      REQUIRE(w.ok());
      if (welded_test_nm < 0) welded_test_nm = w->mesh.num_vertices();
      CHECK(w->mesh.num_vertices() == welded_test_nm);
    }
  }
  // The uncompressed source of test_nm has the same vertex count once welded.
  auto obj = io::read_mesh(kDraco / "test_nm.obj");
  REQUIRE(obj.ok());
  CHECK(obj->mesh.num_faces() == 170);
  auto w = repair_mesh(obj->mesh, RepairOptions{.drop_degenerate_faces = false, .drop_duplicate_faces = false,
                                                .orient_consistently = false});
  REQUIRE(w.ok());
  CHECK(w->mesh.num_vertices() == welded_test_nm);
}

TEST_CASE("a Draco point cloud is refused as such") {
  auto m = io::read_mesh(kDraco / "pc_color.drc");
  REQUIRE_FALSE(m.ok());
  CHECK(m.status().code() == ErrorCode::kUnsupported);
  CHECK(m.status().message().find("point cloud") != std::string::npos);
}

TEST_CASE("bun_zipper.ply (Stanford ASCII PLY) matches bunny_gltf.drc's face count") {
  auto ply = io::read_mesh(kDraco / "bun_zipper.ply");
  REQUIRE(ply.ok());
  CHECK(ply->mesh.num_vertices() == 35947);
  CHECK(ply->mesh.num_faces() == 69451);
  CHECK(ply->report.warnings.empty());
}

TEST_CASE("Draco's Box GLBs: compressed and plain give the same 24-vertex, 12-triangle box") {
  auto plain = io::read_mesh(kDraco / "Box/glTF_Binary/Box.glb");
  auto draco = io::read_mesh(kDraco / "Box/glTF_Binary/Box_Draco.glb");
  REQUIRE(plain.ok());
  REQUIRE(draco.ok());
  CHECK(plain->mesh.num_vertices() == 24);
  CHECK(plain->mesh.num_faces() == 12);
  CHECK(draco->mesh.num_vertices() == 24);
  CHECK(draco->mesh.num_faces() == 12);
  const auto a = bounding_box(plain->mesh), b = bounding_box(draco->mesh);
  CHECK((a.min - b.min).norm() < 1e-3);
  CHECK((a.max - b.max).norm() < 1e-3);
  CHECK(surface_area(plain->mesh) == doctest::Approx(surface_area(draco->mesh)).epsilon(1e-3));
}

TEST_CASE("BoxMetaDraco.gltf (external .bin in its folder, textures, mesh-feature metadata) reads") {
  auto m = io::read_mesh(kDraco / "BoxMetaDraco/glTF/BoxMetaDraco.gltf");
  REQUIRE(m.ok());
  CHECK(m->mesh.num_faces() == 12);
  CHECK(validate_mesh(m->mesh).out_of_range_faces.count == 0);
}

TEST_CASE("glTF-Transform + draco3d bunny fixtures decode to the counts and bounds glTF-Transform reports") {
  std::ifstream csv(kFixtures / "expected.csv");
  REQUIRE(csv.good());
  std::string line;
  std::getline(csv, line);  // header
  int rows = 0;
  while (std::getline(csv, line)) {
    std::stringstream ss(line);
    std::string file, cell;
    std::getline(ss, file, ',');
    std::vector<double> v;
    while (std::getline(ss, cell, ',')) v.push_back(std::stod(cell));
    REQUIRE(v.size() == 8);
    CAPTURE(file);
    auto m = io::read_mesh(kFixtures / file);
    REQUIRE(m.ok());
    CHECK(m->report.source_points == static_cast<std::int64_t>(v[0]));
    CHECK(m->mesh.num_faces() == static_cast<Eigen::Index>(v[1]));
    const auto box = bounding_box(m->mesh);
    for (int d = 0; d < 3; ++d) {
      CHECK(box.min(d) == doctest::Approx(v[2 + d]).epsilon(1e-6));
      CHECK(box.max(d) == doctest::Approx(v[5 + d]).epsilon(1e-6));
    }
    CHECK(validate_mesh(m->mesh).out_of_range_faces.count == 0);
    ++rows;
  }
  CHECK(rows == 4);
}
