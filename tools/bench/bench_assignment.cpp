// Linear assignment benchmark (thesis §7.2.2): our solver on random n × n costs, against
// SciPy's linear_sum_assignment on the same matrix when python3-scipy is present (run through
// tools/bench/assignment.sh), and against the greedy row-by-row assignment's cost.
// Usage: bench_assignment N [SEED] [--write FILE]
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <vector>

#include "turnstyle/base/random.h"
#include "turnstyle/decide/style.h"

#include "bench_usage.h"

using namespace turnstyle;

int main(int argc, char** argv) {
  const char* usage = "usage: bench_assignment N [SEED] [--write FILE]";
  bench::answer_help(argc, argv, usage);
  const char* count = bench::positional(argc, argv, 1, nullptr, usage);
  if (count == nullptr) bench::refuse(usage);
  const int n = std::atoi(count);
  const std::uint64_t seed = argc > 2 && std::strcmp(argv[2], "--write") != 0 ? std::strtoull(argv[2], nullptr, 10) : 1;
  const char* write = nullptr;
  for (int i = 2; i + 1 < argc; ++i) {
    if (std::strcmp(argv[i], "--write") == 0) write = argv[i + 1];
  }
  Rng rng(seed);
  Eigen::MatrixXd cost(n, n);
  for (Eigen::Index i = 0; i < cost.size(); ++i) cost.data()[i] = rng.uniform(0.0, 100.0);
  if (write != nullptr) {
    std::ofstream f(write, std::ios::binary);
    f.write(reinterpret_cast<const char*>(cost.data()), static_cast<std::streamsize>(sizeof(double) * static_cast<std::size_t>(cost.size())));
  }
  const auto t0 = std::chrono::steady_clock::now();
  auto a = solve_assignment(cost);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!a.ok()) {
    std::fprintf(stderr, "%s\n", a.status().to_string().c_str());
    return 1;
  }
  // Greedy: each row takes its cheapest free column.
  std::vector<bool> used(static_cast<std::size_t>(n), false);
  double greedy = 0;
  for (int r = 0; r < n; ++r) {
    int best = -1;
    for (int c = 0; c < n; ++c) {
      if (!used[static_cast<std::size_t>(c)] && (best < 0 || cost(r, c) < cost(r, best))) best = c;
    }
    used[static_cast<std::size_t>(best)] = true;
    greedy += cost(r, best);
  }
  std::printf("n %d  ours %.4f s  cost %.6f  greedy cost %.6f (ours/greedy %.3f)\n", n, seconds, a->cost, greedy, a->cost / greedy);
  return 0;
}
