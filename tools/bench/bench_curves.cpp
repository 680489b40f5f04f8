// Benchmark: outline extraction and the 45 × 45 distance matrix of 256-point outline curves
// (the chess experiment's size), CTIW against discrete TIW and DTW measured in the same run.
// Usage: bench_curves [--curves N] [--samples S] [--resolution K] [--threads T]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>

#include "turnstyle/base/random.h"
#include "turnstyle/shape/curves.h"
#include "turnstyle/shape/outline.h"
#include "turnstyle/synth/synthetic.h"

#include "bench_usage.h"

using namespace turnstyle;

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// A random chess-like profile: base, stem, optional collar, head.
std::vector<synth::ProfilePoint> random_profile(Rng& rng) {
  const double base = rng.uniform(0.8, 1.1), stem = rng.uniform(0.25, 0.45), h = rng.uniform(1.2, 2.2);
  std::vector<synth::ProfilePoint> p = {{0, 0}, {base, 0}, {base, 0.1}, {0.7 * base, 0.2}, {stem, 0.35},
                                        {stem * rng.uniform(0.8, 1.0), 0.6 * h}};
  if (rng.uniform() < 0.7) {
    const double c = rng.uniform(0.5, 0.8);
    p.push_back({c, 0.62 * h});
    p.push_back({c, 0.66 * h});
  }
  const double head = rng.uniform(0.2, 0.35);
  for (int i = 0; i <= 12; ++i) {
    const double a = (-80.0 + 170.0 * i / 12) * M_PI / 180;
    p.push_back({head * std::cos(a), 0.7 * h + head + head * std::sin(a)});
  }
  p.back().radius = 0;
  return p;
}

}  // namespace

int main(int argc, char** argv) {
  bench::answer_help(argc, argv, "usage: bench_curves [--curves N (45)] [--samples N (256)] [--resolution R] [--threads T (2)]");
  int count = 45, samples = 256, resolution = CtiwOptions{}.resolution;
  unsigned threads = 2;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--curves") count = std::atoi(argv[i + 1]);
    if (flag == "--samples") samples = std::atoi(argv[i + 1]);
    if (flag == "--resolution") resolution = std::atoi(argv[i + 1]);
    if (flag == "--threads") threads = static_cast<unsigned>(std::atoi(argv[i + 1]));
  }
  Rng rng(2026);
  std::vector<Curve> curves;
  double outline_seconds = 0;
  std::int64_t faces = 0;
  for (int k = 0; k < count; ++k) {
    const Mesh piece = synth::revolution_surface(random_profile(rng), 64 + static_cast<int>(rng.below(64)), 200);
    const Mesh scan = synth::add_vertex_noise(synth::transform_mesh(piece, synth::random_similarity(k)), 1e-3, k);
    faces += scan.num_faces();
    OutlineOptions o;
    o.samples = samples;
    const auto t0 = std::chrono::steady_clock::now();
    auto out = outline(scan, o);
    outline_seconds += seconds_since(t0);
    if (!out.ok()) {
      std::fprintf(stderr, "outline failed: %s\n", out.status().to_string().c_str());
      return 1;
    }
    curves.push_back(out->curve);
  }
  std::printf("outline: %d pieces, %.0f faces on average, %.1f ms per piece\n", count,
              static_cast<double>(faces) / count, 1e3 * outline_seconds / count);
  const double pairs = count * (count - 1) / 2.0;
  auto run = [&](const char* name, auto fn, unsigned t) {
    const auto t0 = std::chrono::steady_clock::now();
    auto D = distance_matrix(curves, fn, t);
    const double s = seconds_since(t0);
    if (!D.ok()) {
      std::fprintf(stderr, "%s failed: %s\n", name, D.status().to_string().c_str());
      std::exit(1);
    }
    std::printf("%-5s %u thread(s): %8.2f s total, %8.2f ms per pair (%g pairs, %d points)\n", name, t, s, 1e3 * s / pairs,
                pairs, samples);
    return s;
  };
  auto ctiw = [&](const Curve& a, const Curve& b) -> Result<double> {
    TS_ASSIGN_OR_RETURN(auto w, ctiw_distance(a, b, {resolution, false}));
    return w.distance;
  };
  auto tiw = [](const Curve& a, const Curve& b) -> Result<double> {
    TS_ASSIGN_OR_RETURN(auto w, tiw_distance(a, b));
    return w.distance;
  };
  auto dtw = [](const Curve& a, const Curve& b) -> Result<double> {
    TS_ASSIGN_OR_RETURN(auto w, dtw_distance(a, b));
    return w.distance;
  };
  const double t_dtw = run("DTW", dtw, threads);
  const double t_tiw = run("TIW", tiw, threads);
  const double t_ctiw1 = run("CTIW", ctiw, 1);
  const double t_ctiw = threads > 1 ? run("CTIW", ctiw, threads) : t_ctiw1;
  std::printf("ratios: CTIW / TIW = %.1f, CTIW / DTW = %.1f, CTIW 1 thread / %u threads = %.2f (resolution %d)\n",
              t_ctiw / t_tiw, t_ctiw / t_dtw, threads, t_ctiw1 / t_ctiw, resolution);
  return 0;
}
