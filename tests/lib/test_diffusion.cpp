#include <doctest/doctest.h>

#include <cmath>

#include "turnstyle/diffusion.h"
#include "turnstyle/synthetic.h"
#include "turnstyle/topology.h"

using namespace turnstyle;

namespace {
Result<Eigen::VectorXd> adf_of(const Mesh& m, double t) {
  TS_ASSIGN_OR_RETURN(auto L, cotan_laplacian(m));
  TS_ASSIGN_OR_RETURN(auto M, mass_matrix(m));
  TS_ASSIGN_OR_RETURN(auto basis, adf_eigenbasis(L.L, M, t));
  return auto_diffusion(basis, t);
}
}  // namespace

TEST_CASE("ADF is invariant under rigid motion and (area-rescaled) uniform scaling") {
  const Mesh m = synth::tentacles({0.8, 1.3, 1.8}, 4, 9).mesh;
  const auto sim = synth::random_similarity(4, 10.0, 0.5, 3.0);
  auto a = adf_of(m, 0.5), b = adf_of(synth::transform_mesh(m, sim), 0.5);
  REQUIRE(a.ok());
  REQUIRE(b.ok());
  // φ² scales with 1/area = 1/s², eigenvalue ratios λᵢ/λ₁ not at all.
  const Eigen::VectorXd scaled = *b * sim.scale * sim.scale;
  CHECK((scaled - *a).cwiseAbs().maxCoeff() / a->cwiseAbs().maxCoeff() < 1e-8);
}

TEST_CASE("on the tentacles shape at t = 0.5 every tip is a local maximum of the ADF") {
  const auto t = synth::tentacles({0.6, 1.0, 1.4, 1.8, 2.2}, 4, 7);
  auto adf = adf_of(t.mesh, 0.5);
  REQUIRE(adf.ok());
  const auto inc = edge_incidence(t.mesh.triangles);
  for (auto tip : t.tips) {
    CAPTURE(tip);
    for (const auto& e : inc.edges) {
      if (e[0] == tip) CHECK((*adf)(tip) > (*adf)(e[1]));
      if (e[1] == tip) CHECK((*adf)(tip) > (*adf)(e[0]));
    }
  }
}

TEST_CASE("normalized ADF integrates to one — HKS and heat-kernel rows agree with the ADF") {
  const Mesh m = synth::icosphere(3);
  auto L = cotan_laplacian(m);
  auto M = mass_matrix(m);
  REQUIRE(L.ok());
  REQUIRE(M.ok());
  auto basis = adf_eigenbasis(L->L, *M, 0.25);
  REQUIRE(basis.ok());
  auto n = normalized_auto_diffusion(*basis, 0.25);
  REQUIRE(n.ok());
  CHECK(M->diagonal().dot(*n) == doctest::Approx(1.0).epsilon(1e-9));
  const double lambda1 = *first_nonzero_eigenvalue(*basis);
  const double times[] = {0.25 / lambda1};
  const Eigen::MatrixXd hks = heat_kernel_signature(*basis, times);
  auto row = heat_kernel_row(*basis, 5, times[0]);
  REQUIRE(row.ok());
  CHECK((*row)(5) == doctest::Approx(hks(5, 0)).epsilon(1e-12));
  // ADF excludes φ₀: HKS − ADF = φ₀² = 1/area (truncation apart).
  auto adf = auto_diffusion(*basis, 0.25);
  REQUIRE(adf.ok());
  CHECK(hks(5, 0) - (*adf)(5) == doctest::Approx(1.0 / M->diagonal().sum()).epsilon(0.02));
  CHECK_FALSE(heat_kernel_row(*basis, -1, 1.0).ok());
  CHECK_FALSE(auto_diffusion(*basis, 0.0).ok());
  // A basis too short for the truncation rule is an error, not a silently short sum: the
  // first three pairs (complete up to the third eigenvalue) at the t the full basis answers.
  Eigenbasis short_basis = *basis;
  short_basis.values.conservativeResize(3);
  short_basis.vectors.conservativeResize(Eigen::NoChange, 3);
  short_basis.complete_below = short_basis.values(2);
  const auto too_short = auto_diffusion(short_basis, 0.25);
  CHECK(too_short.status().code() == ErrorCode::kInvalidArgument);
  CHECK(too_short.status().message().find("needs λ up to") != std::string::npos);
  CHECK(normalized_auto_diffusion(short_basis, 0.25).status().code() == ErrorCode::kInvalidArgument);
  CHECK(normalized_auto_diffusion(*basis, 0.25).ok());
}

TEST_CASE("ADF, HKS and heat-kernel rows from a single-precision basis agree with the double one") {
  const Mesh m = synth::tentacles({0.8, 1.3, 1.8}, 4, 9).mesh;
  auto L = cotan_laplacian(m);
  auto M = mass_matrix(m);
  REQUIRE(L.ok());
  REQUIRE(M.ok());
  EigenOptions single;
  single.float_vectors = true;
  auto d = adf_eigenbasis(L->L, *M, 0.1);
  auto f = adf_eigenbasis(L->L, *M, 0.1, kAdfDelta, single);
  REQUIRE(d.ok());
  REQUIRE(f.ok());
  REQUIRE(f->vectors.size() == 0);
  REQUIRE(f->vectors_f32.cols() == d->vectors.cols());
  auto relative = [](const Eigen::MatrixXd& x, const Eigen::MatrixXd& y) { return (x - y).cwiseAbs().maxCoeff() / y.cwiseAbs().maxCoeff(); };
  auto adf_d = auto_diffusion(*d, 0.1), adf_f = auto_diffusion(*f, 0.1);
  auto n_d = normalized_auto_diffusion(*d, 0.1), n_f = normalized_auto_diffusion(*f, 0.1);
  REQUIRE(adf_d.ok());
  REQUIRE(adf_f.ok());
  REQUIRE(n_d.ok());
  REQUIRE(n_f.ok());
  CHECK(relative(*adf_f, *adf_d) < 1e-5);
  CHECK(relative(*n_f, *n_d) < 1e-5);
  const double times[] = {0.5, 2.0};
  CHECK(relative(heat_kernel_signature(*f, times), heat_kernel_signature(*d, times)) < 1e-5);
  auto row_d = heat_kernel_row(*d, 11, 0.5), row_f = heat_kernel_row(*f, 11, 0.5);
  REQUIRE(row_d.ok());
  REQUIRE(row_f.ok());
  CHECK(relative(*row_f, *row_d) < 1e-5);
  CHECK(relative(*row_f, *row_d) > 0);  // really the rounded basis
  CHECK_FALSE(heat_kernel_row(*f, f->vertices(), 0.5).ok());
}
