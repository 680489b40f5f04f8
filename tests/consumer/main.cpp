// Uses the installed library the way a host application would: synthesize, encode, decode,
// validate; and a shape library file (turnstyle::store). Exits non-zero if anything is off.
#include <cstdio>
#include <filesystem>
#include <string>

#include "turnstyle/base/version.h"
#include "turnstyle/io/gltf.h"
#include "turnstyle/io/mesh_io.h"
#include "turnstyle/io/sqlite_library.h"
#include "turnstyle/mesh/validate.h"
#include "turnstyle/synth/synthetic.h"

int main() {
  const turnstyle::Mesh torus = turnstyle::synth::uv_torus(1.0, 0.3, 24, 12);
  turnstyle::io::WriteOptions options;
  options.draco = true;
  auto glb = turnstyle::io::encode_glb(torus, options);
  if (!glb.ok()) return std::fprintf(stderr, "%s\n", glb.status().to_string().c_str()), 1;
  auto back = turnstyle::io::decode_mesh(*glb);
  if (!back.ok()) return std::fprintf(stderr, "%s\n", back.status().to_string().c_str()), 1;
  const auto report = turnstyle::validate_mesh(back->mesh);
  std::printf("turnstyle %s: torus through Draco GLB, %lld faces, genus %lld\n", turnstyle::version_string(),
              static_cast<long long>(report.num_faces), static_cast<long long>(report.components.at(0).genus));
  if (report.components.at(0).genus != 1) return 1;
  const std::filesystem::path db = std::filesystem::temp_directory_path() / ("turnstyle_consumer_" + std::to_string(report.num_faces) + ".db");
  for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(db.string() + suffix);
  auto library = turnstyle::io::SqliteLibrary::open(db, turnstyle::io::LibraryAccess::kCreate);
  if (!library.ok()) return std::fprintf(stderr, "%s\n", library.status().to_string().c_str()), 1;
  auto summary = turnstyle::summarize(**library);
  if (!summary.ok() || summary->shapes != 0) return 1;
  std::printf("an empty shape library at %s\n", db.string().c_str());
  library->reset();
  for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(db.string() + suffix);
  return 0;
}
