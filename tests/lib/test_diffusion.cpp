#include <doctest/doctest.h>

#include <cmath>

#include "turnstyle/mesh/topology.h"
#include "turnstyle/spectral/diffusion.h"
#include "turnstyle/synth/synthetic.h"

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

namespace {
Result<Eigen::VectorXd> adf_signature_of(const Mesh& m, int k) {
  EigenOptions eo;
  eo.k = k;
  TS_ASSIGN_OR_RETURN(auto basis, mesh_eigenbasis(m, eo));
  TS_ASSIGN_OR_RETURN(auto M, mass_matrix(m));
  return adf_signature(basis, M.diagonal());
}
}  // namespace

TEST_CASE("ADF signature: weighted quantiles of the ADF over its mean, interpolated between vertices") {
  // One eigenpair whose φ² is 1, 2, 3, 4 on four vertices of equal area: ADF_t ∝ φ² at every t,
  // its ratios to the mean 0.4, 0.8, 1.2, 1.6 at area shares 0.25, 0.5, 0.75, 1.
  Eigenbasis b;
  b.values = Eigen::VectorXd::Constant(1, 2.0);
  b.vectors = Eigen::Vector4d(1.0, 2.0, 3.0, 4.0).cwiseSqrt();
  auto s = adf_signature(b, Eigen::Vector4d::Constant(0.25));
  REQUIRE(s.ok());
  REQUIRE(s->size() == kAdfSignatureSize);
  const double expected[kAdfSignatureQuantiles] = {0.4, 0.4, 0.4, 0.56, 0.72, 0.88, 1.04, 1.2, 1.36, 1.52};
  for (Eigen::Index j = 0; j < static_cast<Eigen::Index>(kAdfSignatureTimes.size()); ++j) {
    for (int q = 0; q < kAdfSignatureQuantiles; ++q) {
      CAPTURE(j);
      CAPTURE(q);
      CHECK((*s)(j * kAdfSignatureQuantiles + q) == doctest::Approx(std::log(expected[q])).epsilon(1e-12));
    }
  }
  CHECK(adf_signature_distance(*s, *s) == 0.0);
  CHECK(adf_signature_distance(*s, Eigen::VectorXd()) == 0.0);  // nothing in common
  CHECK(adf_signature_distance(*s, Eigen::VectorXd::Zero(kAdfSignatureSize)) == doctest::Approx(s->cwiseAbs().mean()));
  // The areas weigh the vertices: with half of the surface on the last vertex the mean is 3,
  // the ratios 1/3, 2/3, 1, 4/3 at shares 1/6, 1/3, 1/2, 1, and the 95 % quantile 1 + 0.9 / 3.
  auto heavy = adf_signature(b, Eigen::Vector4d(1.0, 1.0, 1.0, 3.0) / 6.0);
  REQUIRE(heavy.ok());
  CHECK((*heavy)(kAdfSignatureQuantiles - 1) == doctest::Approx(std::log(1.3)).epsilon(1e-12));
  CHECK((*heavy)(0) == doctest::Approx(std::log(1.0 / 3.0)).epsilon(1e-12));
  // Errors: areas not one per vertex, negative or summing to zero, a basis of zero modes only.
  CHECK(adf_signature(b, Eigen::Vector3d::Constant(1.0)).status().code() == ErrorCode::kInvalidArgument);
  CHECK(adf_signature(b, Eigen::Vector4d(1.0, -1.0, 1.0, 1.0)).status().code() == ErrorCode::kInvalidArgument);
  CHECK(adf_signature(b, Eigen::Vector4d::Zero()).status().code() == ErrorCode::kInvalidArgument);
  b.zero_modes = 1;
  CHECK_FALSE(adf_signature(b, Eigen::Vector4d::Constant(0.25)).ok());
}

TEST_CASE("ADF signature of a sphere is zero: its ADF is constant over complete eigenspaces") {
  // 1 + 3 + 5 + 7 + 9 pairs: the zero mode and the spherical harmonics of degree 1 to 4, whose
  // squares sum to a constant on each degree (the addition theorem).
  // (Measured: 1.3e-3 at level 4.) A basis that cuts degree 5's eleven harmonics after six
  // breaks the symmetry (0.10), and an ellipsoid (one axis doubled) is far from the sphere (0.09).
  auto sphere = adf_signature_of(synth::icosphere(4), 25);
  REQUIRE(sphere.ok());
  CHECK(sphere->cwiseAbs().maxCoeff() < 5e-3);
  auto cut = adf_signature_of(synth::icosphere(4), 31);
  REQUIRE(cut.ok());
  CHECK(cut->cwiseAbs().maxCoeff() > 0.05);
  Mesh ellipsoid = synth::icosphere(4);
  ellipsoid.positions.col(2) *= 2.0;
  auto other = adf_signature_of(ellipsoid, 25);
  REQUIRE(other.ok());
  CHECK(adf_signature_distance(*sphere, *other) > 0.05);
}

TEST_CASE("ADF signature is invariant under rigid motion, uniform scaling and vertex order") {
  const Mesh m = synth::tentacles({0.8, 1.3, 1.8}, 4, 9).mesh;
  auto a = adf_signature_of(m, 31);
  REQUIRE(a.ok());
  auto b = adf_signature_of(synth::transform_mesh(m, synth::random_similarity(4, 10.0, 0.5, 3.0)), 31);
  REQUIRE(b.ok());
  CHECK((*a - *b).cwiseAbs().maxCoeff() < 1e-6);
  // The vertices reversed (the triangles renumbered with them).
  Mesh reversed = m;
  const Eigen::Index n = m.num_vertices();
  for (Eigen::Index v = 0; v < n; ++v) reversed.positions.row(n - 1 - v) = m.positions.row(v);
  reversed.triangles = m.triangles.unaryExpr([n](auto v) { return static_cast<decltype(v)>(n - 1 - v); });
  auto c = adf_signature_of(reversed, 31);
  REQUIRE(c.ok());
  CHECK((*a - *c).cwiseAbs().maxCoeff() < 1e-6);
  // A different shape is not within that tolerance.
  auto d = adf_signature_of(synth::tentacles({0.8, 1.3, 2.4}, 4, 9).mesh, 31);
  REQUIRE(d.ok());
  CHECK(adf_signature_distance(*a, *d) > 0.01);
}
