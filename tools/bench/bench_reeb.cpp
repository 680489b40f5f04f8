// Reeb graph sweep benchmark (thesis §2.2, Algorithm 1): a height function on an icosphere
// of about a million triangles, one core. The reference in the same run is a sort of the
// vertex values, the sweep's unavoidable first step, so the ratio says what the sweep adds.
// Usage: bench_reeb [LEVEL]   (level 8: 1.31M triangles)
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <numeric>
#include <vector>

#include "turnstyle/reeb/reeb.h"
#include "turnstyle/synth/synthetic.h"

#include "bench_usage.h"

using namespace turnstyle;

int main(int argc, char** argv) {
  const char* usage = "usage: bench_reeb [ICOSPHERE LEVEL (8)]";
  bench::answer_help(argc, argv, usage);
  const int level = std::atoi(bench::positional(argc, argv, 1, "8", usage));
  const Mesh m = synth::icosphere(level);
  const Eigen::VectorXd f = m.positions * Eigen::Vector3d(0.3, -0.5, 0.81).normalized();
  auto t0 = std::chrono::steady_clock::now();
  std::vector<Eigen::Index> order(static_cast<std::size_t>(f.size()));
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](Eigen::Index a, Eigen::Index b) { return f(a) < f(b) || (f(a) == f(b) && a < b); });
  const double sort_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  t0 = std::chrono::steady_clock::now();
  auto g = reeb_graph(m, f);
  const double reeb_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!g.ok()) {
    std::fprintf(stderr, "%s\n", g.status().to_string().c_str());
    return 1;
  }
  std::printf("icosphere level %d: %lld vertices, %lld triangles\n", level, static_cast<long long>(m.num_vertices()),
              static_cast<long long>(m.num_faces()));
  std::printf("reeb_graph %.3f s (%zu nodes, %zu edges, %lld loops); sort alone %.3f s; ratio reeb/sort %.1f\n", reeb_s, g->nodes.size(),
              g->edges.size(), static_cast<long long>(g->loops()), sort_s, reeb_s / sort_s);
  return 0;
}
