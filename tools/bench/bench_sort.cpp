// Sorting benchmark (thesis §7.2.2, §7.2.2.1): single- and multi-step sort_shapes on a
// chess-like dissimilarity matrix — S styles × F functions, the training set one whole style
// plus one function of every style (the thesis's protocol), every other shape a query of
// unknown labels. d(a, b) = style gap + function gap + noise, with the gaps drawn per pair of
// labels so that neither side is trivially separable. Prints the time of each mode (best of
// REPEATS), the steps taken, the labels right, and with --labels the labels of every query
// (to compare two builds of the solver, or thread counts, on the same input).
// Usage: bench_sort [STYLES] [FUNCTIONS] [SEED] [--repeats R] [--threads T] [--labels]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <vector>

#include "turnstyle/base/random.h"
#include "turnstyle/decide/style.h"

#include "bench_usage.h"

using namespace turnstyle;

int main(int argc, char** argv) {
  bench::answer_help(argc, argv, "usage: bench_sort [STYLES ≥ 2 (9)] [FUNCTIONS ≥ 2 (5)] [SEED (1)] [--repeats R] [--threads T] [--labels]");
  std::vector<long> numbers;
  int repeats = 5;
  unsigned threads = 1;
  bool print_labels = false;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--repeats") == 0 && i + 1 < argc) {
      repeats = std::max(1, std::atoi(argv[++i]));
    } else if (std::strcmp(argv[i], "--threads") == 0 && i + 1 < argc) {
      threads = static_cast<unsigned>(std::max(0, std::atoi(argv[++i])));
    } else if (std::strcmp(argv[i], "--labels") == 0) {
      print_labels = true;
    } else {
      numbers.push_back(std::strtol(argv[i], nullptr, 10));
    }
  }
  const int styles = numbers.size() > 0 ? static_cast<int>(numbers[0]) : 9;
  const int functions = numbers.size() > 1 ? static_cast<int>(numbers[1]) : 5;
  const auto seed = numbers.size() > 2 ? static_cast<std::uint64_t>(numbers[2]) : 1;
  if (styles < 2 || functions < 2 || styles * functions > 4096) {
    std::fprintf(stderr, "usage: bench_sort [STYLES ≥ 2] [FUNCTIONS ≥ 2] [SEED] [--repeats R] [--threads T] [--labels]\n");
    return 2;
  }
  Rng rng(seed);
  Eigen::MatrixXd style_gap(styles, styles), function_gap(functions, functions);
  for (int a = 0; a < styles; ++a) {
    for (int b = 0; b <= a; ++b) style_gap(a, b) = style_gap(b, a) = a == b ? 0.0 : rng.uniform(0.5, 1.5);
  }
  for (int a = 0; a < functions; ++a) {
    for (int b = 0; b <= a; ++b) function_gap(a, b) = function_gap(b, a) = a == b ? 0.0 : rng.uniform(1.0, 3.0);
  }
  std::vector<ShapeLabel> truth, known;
  for (int s = 0; s < styles; ++s) {
    for (int f = 0; f < functions; ++f) {
      truth.push_back({s, f});
      known.push_back(s == 0 || f == functions - 1 ? ShapeLabel{s, f} : ShapeLabel{kUnknownLabel, kUnknownLabel});
    }
  }
  const auto n = static_cast<Eigen::Index>(truth.size());
  Eigen::MatrixXd d = Eigen::MatrixXd::Zero(n, n);
  for (Eigen::Index a = 0; a < n; ++a) {
    for (Eigen::Index b = 0; b < a; ++b) {
      const ShapeLabel& x = truth[static_cast<std::size_t>(a)];
      const ShapeLabel& y = truth[static_cast<std::size_t>(b)];
      d(a, b) = d(b, a) = style_gap(x.style, y.style) + function_gap(x.function, y.function) + 0.8 * std::abs(rng.normal());
    }
  }
  const auto queries = std::count_if(known.begin(), known.end(), [](const ShapeLabel& l) { return !l.complete(); });
  for (const bool multistep : {false, true}) {
    double best = std::numeric_limits<double>::infinity();
    Result<SortResult> sorted = Status(ErrorCode::kInternal, "not run");
    for (int r = 0; r < repeats; ++r) {
      const auto t0 = std::chrono::steady_clock::now();
      sorted = sort_shapes(d, known, styles, functions, {.multistep = multistep, .threads = threads});
      best = std::min(best, std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    }
    if (!sorted.ok()) return std::fprintf(stderr, "%s\n", sorted.status().to_string().c_str()), 1;
    int right = 0, functions_right = 0;
    for (std::size_t i = 0; i < known.size(); ++i) {
      if (known[i].complete()) continue;
      right += sorted->labels[i] == truth[i];
      functions_right += sorted->labels[i].function == truth[i].function;
    }
    std::printf("%s: %d styles × %d functions, %ld queries among %ld shapes: %.3f ms (best of %d), %d steps, %u threads, labels right %d (functions %d)\n",
                multistep ? "multi-step " : "single-step", styles, functions, static_cast<long>(queries), static_cast<long>(n), best, repeats,
                sorted->steps, threads, right, functions_right);
    if (print_labels) {
      for (std::size_t i = 0; i < known.size(); ++i) {
        if (!known[i].complete()) std::printf("  %zu %d %d %.17g\n", i, sorted->labels[i].style, sorted->labels[i].function, sorted->cost[i]);
      }
    }
  }
  return 0;
}
