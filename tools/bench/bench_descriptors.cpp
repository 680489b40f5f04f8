// Benchmark: all 56 local descriptors + D2 (two samplings of 1000 base points) for a
// ~100k-vertex scan, on 1 and 2 threads. Usage: bench_descriptors [--vertices N]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "turnstyle/shape/descriptors.h"
#include "turnstyle/synth/synthetic.h"

#include "bench_usage.h"

using namespace turnstyle;

int main(int argc, char** argv) {
  bench::answer_help(argc, argv, "usage: bench_descriptors [--vertices N (~100000)]");
  int rings = 400;
  if (argc == 3 && std::string(argv[1]) == "--vertices") rings = std::max(8, std::atoi(argv[2]) / 256);
  std::vector<synth::ProfilePoint> p = {{0, 0}, {1, 0}, {1, 0.15}, {0.45, 0.35}, {0.33, 1.0}, {0.7, 0.9}, {0.3, 1.1}, {0.26, 1.4}, {0, 1.6}};
  const Mesh scan = synth::add_vertex_noise(
      synth::transform_mesh(synth::revolution_surface(p, 256, rings), synth::random_similarity(3)), 1e-3, 3);
  std::printf("scan: %lld vertices, %lld faces\n", static_cast<long long>(scan.num_vertices()),
              static_cast<long long>(scan.num_faces()));
  double t1 = 0;
  for (unsigned threads : {1u, 2u}) {
    DescriptorOptions o;
    o.threads = threads;
    const auto t0 = std::chrono::steady_clock::now();
    auto d = compute_descriptors(scan, o);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!d.ok()) {
      std::fprintf(stderr, "%s\n", d.status().to_string().c_str());
      return 1;
    }
    if (threads == 1) t1 = s;
    std::printf("%u thread(s): %.3f s wall for %d descriptors × 2 samplings of %d base points\n", threads, s,
                kDescriptorCount, o.base_points);
    if (threads == 2) std::printf("speed-up 1 → 2 threads: %.2f; target < 1 s on 2 threads: %s\n", t1 / s, s < 1.0 ? "met" : "NOT met");
  }
  return 0;
}
