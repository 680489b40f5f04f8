// Uses the installed library the way a host application would: synthesize, encode, decode,
// validate. Exits non-zero if anything is off.
#include <cstdio>

#include "turnstyle/io/gltf.h"
#include "turnstyle/io/mesh_io.h"
#include "turnstyle/synthetic.h"
#include "turnstyle/validate.h"
#include "turnstyle/version.h"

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
  return report.components.at(0).genus == 1 ? 0 : 1;
}
