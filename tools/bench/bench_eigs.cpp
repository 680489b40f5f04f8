// Eigensolver benchmark, ours against SciPy's eigsh (ARPACK + SuperLU) on the same matrices.
//   bench_eigs make DIR --vertices N [--mesh FILE]   writes DIR/L.mtx, DIR/M.mtx (Matrix Market)
//   bench_eigs solve DIR --k K [--threads T] [--window W] [--solver block|spectra] [--vectors double|float32]   solves, writes DIR/ours.txt, prints timings
//   bench_eigs mesh --vertices N --k K [--repeat R] [--threads T]   mesh_eigenbasis on bumpy_sphere(N, 1) R times: the C++ side
//       of tools/bench/python_overhead.py (the same call turnstyle.laplace_eigenpairs makes)
// tools/bench/eigs.sh runs both sides under /usr/bin/time and prints the ratios.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

#include <unsupported/Eigen/SparseExtra>

#include "turnstyle/io/mesh_io.h"
#include "turnstyle/mesh/repair.h"
#include "turnstyle/spectral/spectral.h"
#include "turnstyle/synth/synthetic.h"

#include "bench_usage.h"

using namespace turnstyle;

int main(int argc, char** argv) {
  const char* usage = "usage: bench_eigs make DIR --vertices N [--mesh FILE] | solve DIR --k K [--threads T] | mesh --vertices N [--k K] [--repeat R]";
  bench::answer_help(argc, argv, usage);
  const char* first = bench::positional(argc, argv, 1, nullptr, usage);
  if (first == nullptr) bench::refuse(usage);
  const std::string mode = first, dir = mode == "mesh" || argc < 3 ? "" : bench::positional(argc, argv, 2, "", usage);
  int repeat = 1;
  std::int64_t vertices = 10000;
  int k = 100;
  unsigned threads = 0;
  int window = EigenOptions{}.window;
  bool block = true;
  bool float_vectors = false;
  std::string mesh_path;
  for (int i = mode == "mesh" ? 2 : 3; i + 1 < argc; i += 2) {
    const std::string f = argv[i];
    if (f == "--repeat") repeat = std::max(1, std::atoi(argv[i + 1]));
    if (f == "--vertices") vertices = std::atoll(argv[i + 1]);
    if (f == "--k") k = std::atoi(argv[i + 1]);
    if (f == "--threads") threads = static_cast<unsigned>(std::atoi(argv[i + 1]));
    if (f == "--mesh") mesh_path = argv[i + 1];
    if (f == "--window") window = std::atoi(argv[i + 1]);
    if (f == "--solver") block = std::string(argv[i + 1]) != "spectra";
    if (f == "--vectors") float_vectors = std::string(argv[i + 1]) == "float32";
  }
  if (mode == "mesh") {
    const Mesh mesh = synth::bumpy_sphere(vertices, 1);
    EigenOptions o;
    o.k = k;
    o.threads = threads;
    for (int r = 0; r < repeat; ++r) {
      const auto t0 = std::chrono::steady_clock::now();
      auto b = mesh_eigenbasis(mesh, o);
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (!b.ok()) return std::fprintf(stderr, "%s\n", b.status().to_string().c_str()), 1;
      std::printf("c++ %lld vertices k=%d: %.6f s (lambda_k %.12g)\n", static_cast<long long>(mesh.num_vertices()), k, s, b->values(k - 1));
    }
    return 0;
  }
  if (argc < 3) return std::fprintf(stderr, "usage: bench_eigs make|solve DIR ...\n"), 2;
  if (mode == "make") {
    Mesh mesh;
    if (!mesh_path.empty()) {
      auto m = io::read_mesh(mesh_path);
      if (!m.ok()) return std::fprintf(stderr, "%s\n", m.status().to_string().c_str()), 1;
      RepairOptions ro;
      ro.keep_largest_component = true;
      auto r = repair_mesh(m->mesh, ro);
      if (!r.ok()) return std::fprintf(stderr, "%s\n", r.status().to_string().c_str()), 1;
      mesh = r->mesh;
    } else {
      mesh = synth::bumpy_sphere(vertices, 1);
    }
    // Unit area, so that σ and tolerances mean the same on every mesh.
    mesh.positions /= std::sqrt(surface_area(mesh));
    const auto t0 = std::chrono::steady_clock::now();
    auto L = cotan_laplacian(mesh);
    auto M = mass_matrix(mesh);
    if (!L.ok() || !M.ok()) return std::fprintf(stderr, "operators failed\n"), 1;
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    Eigen::saveMarket(L->L, dir + "/L.mtx");
    Eigen::saveMarket(*M, dir + "/M.mtx");
    std::printf("mesh: %lld vertices, %lld faces; L and M built in %.3f s\n", static_cast<long long>(mesh.num_vertices()),
                static_cast<long long>(mesh.num_faces()), s);
    return 0;
  }
  SparseMatrix L, M;
  if (!Eigen::loadMarket(L, dir + "/L.mtx") || !Eigen::loadMarket(M, dir + "/M.mtx")) {
    return std::fprintf(stderr, "cannot read %s/{L,M}.mtx\n", dir.c_str()), 1;
  }
  EigenOptions o;
  o.k = k;
  o.threads = threads;
  o.window = window;
  o.block_lanczos = block;
  o.float_vectors = float_vectors;
  o.sigma = -1.0;  // unit-area mesh (BENCHMARKING.md: σ ≈ −1 keeps residuals near 1e-11)
  const auto t0 = std::chrono::steady_clock::now();
  auto b = laplace_eigenpairs(L, M, o);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!b.ok()) return std::fprintf(stderr, "%s\n", b.status().to_string().c_str()), 1;
  double worst = 0;
  Eigen::Index worst_at = 0;
  for (Eigen::Index i = 0; i < b->size(); ++i) {
    const Eigen::VectorXd x = b->vector(i);
    const Eigen::VectorXd r = L * x - b->values(i) * (M * x);
    const double e = r.norm() / std::max(1.0, std::abs(b->values(i)));
    if (e > worst) worst = e, worst_at = i;
  }
  std::ofstream out(dir + "/ours.txt");
  out.precision(17);
  for (Eigen::Index i = 0; i < b->size(); ++i) out << b->values(i) << '\n';
  std::printf("ours: k=%d in %.3f s wall (%lld computed, %d windows, %d factorizations, %lld solves), max residual %.2e (pair %lld, λ = %.6g)\n",
              k, s, static_cast<long long>(b->stats.computed), b->stats.windows, b->stats.factorizations, static_cast<long long>(b->stats.solves), worst,
              static_cast<long long>(worst_at), b->values(worst_at));
  return 0;
}
