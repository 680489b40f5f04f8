// Resource bounds and file access: what the adapters must refuse even when the parsers below
// them would not.
#include <doctest/doctest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>
#include <vector>

#include "turnstyle/io/draco.h"
#include "turnstyle/io/gltf.h"
#include "turnstyle/io/mesh_io.h"
#include "turnstyle/synth/synthetic.h"

#if defined(__unix__)
#include <poll.h>
#include <sys/resource.h>
#include <unistd.h>
#endif

using namespace turnstyle;
namespace fs = std::filesystem;

namespace {

fs::path fresh_dir(const char* name) {
  const fs::path d = fs::temp_directory_path() / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

void write_text(const fs::path& p, const std::string& s) { std::ofstream(p, std::ios::binary) << s; }

/// A .gltf of one triangle whose buffer is the file `uri` (36 bytes of positions + 6 of indices).
std::string triangle_gltf(const std::string& uri) {
  return R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],
  "meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1}]}],
  "accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]},
               {"bufferView":1,"componentType":5123,"count":3,"type":"SCALAR"}],
  "bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":36},{"buffer":0,"byteOffset":36,"byteLength":6}],
  "buffers":[{"byteLength":42,"uri":")" + uri + R"("}]})";
}

std::string triangle_bin() {
  const float p[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const std::uint16_t i[3] = {0, 1, 2};
  std::string s(reinterpret_cast<const char*>(p), 36);
  s.append(reinterpret_cast<const char*>(i), 6);
  return s;
}

std::size_t children_peak_rss_kib() {
#if defined(__unix__)
  rusage u{};
  getrusage(RUSAGE_CHILDREN, &u);
  return static_cast<std::size_t>(u.ru_maxrss);
#else
  return 0;
#endif
}

}  // namespace

TEST_CASE("a .gltf may read files in its own folder only") {
  const fs::path root = fresh_dir("turnstyle_gltf_access");
  const fs::path inner = root / "scan";
  fs::create_directories(inner);
  write_text(inner / "tri.bin", triangle_bin());
  write_text(root / "secret.bin", triangle_bin());

  write_text(inner / "ok.gltf", triangle_gltf("tri.bin"));
  auto ok = io::read_mesh(inner / "ok.gltf");
  REQUIRE(ok.ok());
  CHECK(ok->mesh.num_faces() == 1);

  for (const std::string uri : {"../secret.bin", "/etc/passwd", "./../secret.bin", "sub/../../secret.bin"}) {
    CAPTURE(uri);
    write_text(inner / "bad.gltf", triangle_gltf(uri));
    auto r = io::read_mesh(inner / "bad.gltf");
    REQUIRE_FALSE(r.ok());
    CHECK(r.status().message().find("leaves the glTF's folder") != std::string::npos);
  }
  // A symlink inside the folder that points out of it.
  fs::create_symlink(root / "secret.bin", inner / "link.bin");
  write_text(inner / "link.gltf", triangle_gltf("link.bin"));
  auto link = io::read_mesh(inner / "link.gltf");
  REQUIRE_FALSE(link.ok());
  CHECK(link.status().message().find("link") != std::string::npos);

  // From bytes there is no folder: every external URI is refused.
  const std::string text = triangle_gltf("tri.bin");
  auto bytes = io::read_gltf({reinterpret_cast<const std::uint8_t*>(text.data()), text.size()});
  REQUIRE_FALSE(bytes.ok());
  CHECK(bytes.status().message().find("external URI refused") != std::string::npos);
  fs::remove_all(root);
}

TEST_CASE("a Draco decode runs under a hard memory bound and a deadline") {
  auto drc = io::read_file_bytes(fs::path(TURNSTYLE_FIXTURES_DIR) / "draco" / "bunny_gltf.drc", 1 << 20);
  REQUIRE(drc.ok());
  SUBCASE("normal bound: decodes, and the worker stays well under 256 MiB") {
    const auto t0 = std::chrono::steady_clock::now();
    auto r = io::decode_draco(*drc);
    REQUIRE(r.ok());
    CHECK(r->mesh.num_faces() == 69451);
    CHECK(std::chrono::steady_clock::now() - t0 < std::chrono::seconds(5));
    CHECK(io::draco_memory_bound(61, {}) < (std::size_t{256} << 20));
  }
  SUBCASE("a bound too small for the mesh: refused quickly with a limit error, no crash") {
    io::ReadOptions o;
    o.limits.max_decode_memory_bytes = std::size_t{1} << 20;
    const auto t0 = std::chrono::steady_clock::now();
    auto r = io::decode_draco(*drc, o);
    REQUIRE_FALSE(r.ok());
    CHECK(r.status().code() == ErrorCode::kLimitExceeded);
    CHECK(std::chrono::steady_clock::now() - t0 < std::chrono::seconds(1));
  }
  SUBCASE("a deadline that has passed: the worker is killed and a timeout reported") {
    io::ReadOptions o;
    o.limits.decode_timeout_ms = 0;
    auto r = io::decode_draco(*drc, o);
    REQUIRE_FALSE(r.ok());
    CHECK(r.status().code() == ErrorCode::kTimeout);
  }
  SUBCASE("counts beyond Limits are refused after decoding, before the mesh is built") {
    io::ReadOptions o;
    o.limits.max_faces = 1000;
    auto r = io::decode_draco(*drc, o);
    REQUIRE_FALSE(r.ok());
    CHECK(r.status().code() == ErrorCode::kLimitExceeded);
  }
  SUBCASE("in-process decoding gives the same mesh as the worker") {
    io::ReadOptions o;
    o.draco_isolation = io::DracoIsolation::kInProcess;
    auto a = io::decode_draco(*drc, o);
    auto b = io::decode_draco(*drc);
    REQUIRE(a.ok());
    REQUIRE(b.ok());
    CHECK(a->mesh.triangles == b->mesh.triangles);
    CHECK((a->mesh.positions - b->mesh.positions).cwiseAbs().maxCoeff() == 0.0);
  }
  CHECK(children_peak_rss_kib() < 256 * 1024);
}

TEST_CASE("a kept Draco worker: one process for many decodes, the same bounds, a fresh process after any failure") {
  auto drc = io::read_file_bytes(fs::path(TURNSTYLE_FIXTURES_DIR) / "draco" / "bunny_gltf.drc", 1 << 20);
  REQUIRE(drc.ok());
  io::ReadOptions here;
  here.draco_isolation = io::DracoIsolation::kInProcess;
  auto truth = io::decode_draco(*drc, here);
  REQUIRE(truth.ok());
  io::DracoWorker worker;
  io::ReadOptions kept;
  kept.draco_worker = &worker;
  auto same_as_truth = [&](const Result<io::DracoMesh>& r) {
    REQUIRE_MESSAGE(r.ok(), r.status().to_string());
    CHECK(r->mesh.triangles == truth->mesh.triangles);
    CHECK((r->mesh.positions - truth->mesh.positions).cwiseAbs().maxCoeff() == 0.0);
    CHECK(r->points == truth->points);
  };
#if defined(__unix__)
  // A pipe open while the worker is forked: closing our end must reach its reader, so the
  // worker does not hold the session's descriptors.
  int p[2];
  REQUIRE(::pipe(p) == 0);
#endif
  CHECK(worker.started() == 0);
  for (int i = 0; i < 3; ++i) same_as_truth(io::decode_draco(*drc, kept));
  CHECK(worker.started() == 1);
#if defined(__unix__)
  ::close(p[1]);
  pollfd pfd{p[0], POLLIN, 0};
  REQUIRE(::poll(&pfd, 1, 2000) == 1);
  char c = 0;
  CHECK(::read(p[0], &c, 1) == 0);  // end of file: no other writer holds the pipe
  ::close(p[0]);
#endif
  // Concurrent callers are served one at a time by the same process.
  std::vector<Result<io::DracoMesh>> both(2, Status(ErrorCode::kInternal, "not run"));
  {
    std::thread a([&] { both[0] = worker.decode(*drc, {}); });
    std::thread b([&] { both[1] = worker.decode(*drc, {}); });
    a.join();
    b.join();
  }
  for (const auto& r : both) same_as_truth(r);
  CHECK(worker.started() == 1);
  // Each failure ends the process; the next decode gets a fresh one and decodes right. The
  // memory bound, in a new worker (a warm one may also reuse the ≤ 32 MiB of free heap it holds).
  {
    io::DracoWorker fresh;
    io::ReadOptions small = fresh.read_options();
    small.limits.max_decode_memory_bytes = std::size_t{1} << 20;
    auto bounded = io::decode_draco(*drc, small);
    REQUIRE_FALSE(bounded.ok());
    CHECK(bounded.status().code() == ErrorCode::kLimitExceeded);
    same_as_truth(io::decode_draco(*drc, fresh.read_options()));
    CHECK(fresh.started() == 2);
  }
  io::ReadOptions late = kept;
  late.limits.decode_timeout_ms = 0;
  auto timed_out = io::decode_draco(*drc, late);
  REQUIRE_FALSE(timed_out.ok());
  CHECK(timed_out.status().code() == ErrorCode::kTimeout);
  same_as_truth(io::decode_draco(*drc, kept));
  CHECK(worker.started() == 2);
  const std::vector<std::uint8_t> truncated(drc->begin(), drc->begin() + static_cast<std::ptrdiff_t>(drc->size() / 2));
  auto broken = io::decode_draco(truncated, kept);
  REQUIRE_FALSE(broken.ok());
  io::ReadOptions few = kept;
  few.limits.max_faces = 1000;
  auto too_many = io::decode_draco(*drc, few);
  REQUIRE_FALSE(too_many.ok());
  CHECK(too_many.status().code() == ErrorCode::kLimitExceeded);
  same_as_truth(io::decode_draco(*drc, kept));
  CHECK(worker.started() == 4);
  // A Draco-compressed GLB decodes its primitive through the same options.
  auto glb = io::encode_mesh(truth->mesh, io::MeshFormat::kGlb, {.draco = true});
  REQUIRE(glb.ok());
  auto via_worker = io::decode_mesh(*glb, io::MeshFormat::kGlb, kept);
  auto in_process = io::decode_mesh(*glb, io::MeshFormat::kGlb, here);
  REQUIRE(via_worker.ok());
  REQUIRE(in_process.ok());
  CHECK(via_worker->mesh.triangles == in_process->mesh.triangles);
  CHECK(via_worker->mesh.positions == in_process->mesh.positions);
  CHECK(worker.started() == 4);
  // start() forks only when no worker runs; a session calls it before its first scan.
  REQUIRE(worker.start().ok());
  CHECK(worker.started() == 4);
  io::DracoWorker early;
  REQUIRE(early.start().ok());
  CHECK(early.started() == 1);
  REQUIRE(early.start().ok());
  io::ReadOptions early_options = kept;
  early_options.draco_worker = &early;
  same_as_truth(io::decode_draco(*drc, early_options));
  CHECK(early.started() == 1);
}

TEST_CASE("size fields are checked against Limits before allocation") {
  const Mesh m = synth::icosphere(3);
  io::ReadOptions small;
  small.limits.max_vertices = 100;
  for (auto format : {io::MeshFormat::kPly, io::MeshFormat::kObj, io::MeshFormat::kOff, io::MeshFormat::kGlb,
                      io::MeshFormat::kStl, io::MeshFormat::kDraco}) {
    CAPTURE(io::format_name(format));
    auto bytes = io::encode_mesh(m, format);
    REQUIRE(bytes.ok());
    auto r = io::decode_mesh(*bytes, io::MeshFormat::kUnknown, small);
    REQUIRE_FALSE(r.ok());
    CHECK(r.status().code() == ErrorCode::kLimitExceeded);
  }
  io::ReadOptions tiny_input;
  tiny_input.limits.max_input_bytes = 10;
  auto bytes = io::encode_mesh(m, io::MeshFormat::kPly);
  CHECK(io::decode_mesh(*bytes, io::MeshFormat::kUnknown, tiny_input).status().code() == ErrorCode::kLimitExceeded);
}
