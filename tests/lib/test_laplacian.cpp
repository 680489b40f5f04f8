#include <doctest/doctest.h>

#include <Eigen/Dense>
#include <cmath>

#include "support/meshes.h"
#include "turnstyle/spectral/laplacian.h"
#include "turnstyle/spectral/spectral.h"
#include "turnstyle/synth/synthetic.h"

using namespace turnstyle;

namespace {
std::vector<std::pair<const char*, Mesh>> test_meshes() {
  return {{"icosphere", synth::icosphere(3)},         {"torus", synth::uv_torus(1, 0.3, 40, 16)},
          {"genus2", synth::genus_surface(2, 0.08)},  {"rectangle", synth::rectangle(2, 1, 12, 6)},
          {"tentacles", synth::tentacles({1, 2}, 3, 2).mesh}, {"capsule", synth::capsule(0.5, 2, 24, 10)},
          {"tetrahedron", test::tetrahedron()}};
}
}  // namespace

TEST_CASE("cotan L is symmetric, positive semi-definite and annihilates constants on every test mesh") {
  for (const auto& [name_binding, mesh] : test_meshes()) {
    const auto name = name_binding;  // clang 14 cannot capture a structured binding (CAPTURE is a lambda)
    CAPTURE(name);
    auto L = cotan_laplacian(mesh);
    REQUIRE(L.ok());
    const SparseMatrix asymmetry = L->L - SparseMatrix(L->L.transpose());
    CHECK((asymmetry.nonZeros() == 0 || Eigen::Map<const Eigen::VectorXd>(asymmetry.valuePtr(), asymmetry.nonZeros()).cwiseAbs().maxCoeff() < 1e-12));
    CHECK((L->L * Eigen::VectorXd::Ones(L->L.rows())).cwiseAbs().maxCoeff() < 1e-10);
    // Positive semi-definite: every eigenvalue of the dense matrix on the small meshes (the
    // dense solver is cubic: genus2's 5,730 vertices took minutes under the sanitizers), and
    // on every mesh no negative pivot in LDLᵀ of L + 1e-10·I (Sylvester's law of inertia).
    if (L->L.rows() <= 1000) {
      const Eigen::VectorXd ev = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(Eigen::MatrixXd(L->L), Eigen::EigenvaluesOnly).eigenvalues();
      CHECK(ev.minCoeff() > -1e-10);
    }
    SparseMatrix identity(L->L.rows(), L->L.cols());
    identity.setIdentity();
    CHECK(*count_eigenvalues_below(L->L, identity, -1e-10) == 0);
    CHECK(L->clamped_cotangents == 0);
    for (MassKind kind : {MassKind::kBarycentric, MassKind::kVoronoi}) {
      auto M = mass_matrix(mesh, kind);
      REQUIRE(M.ok());
      CHECK(M->diagonal().minCoeff() > 0);
      CHECK(M->diagonal().sum() == doctest::Approx(surface_area(mesh)).epsilon(1e-12));
    }
  }
}

TEST_CASE("the Dirichlet energy of a linear function is exact: fᵀLf = |∇f|² · area") {
  const Mesh r = synth::rectangle(2, 1, 9, 7);
  auto L = cotan_laplacian(r);
  REQUIRE(L.ok());
  Eigen::VectorXd f = 3 * r.positions.col(0) - 2 * r.positions.col(1);
  CHECK(f.dot(L->L * f) == doctest::Approx(13.0 * 2.0).epsilon(1e-12));
}

TEST_CASE("obtuse and degenerate triangles: Voronoi areas use the obtuse rule, cotangents are bounded, counted and stay positive semi-definite") {
  // One obtuse triangle: corner 0 has the 120° angle.
  const Mesh t = test::make({{0, 0, 0}, {1, 0, 0}, {-0.5, std::sqrt(3.0) / 2, 0}}, {{0, 1, 2}});
  auto M = mass_matrix(t, MassKind::kVoronoi);
  REQUIRE(M.ok());
  const double area = surface_area(t);
  CHECK(M->coeff(0, 0) == doctest::Approx(area / 2));
  CHECK(M->coeff(1, 1) == doctest::Approx(area / 4));
  // A right isoceles triangle is non-obtuse: circumcentric areas 1/4, 1/8, 1/8 of … (legs 1).
  const Mesh right = test::make({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {{0, 1, 2}});
  auto Mr = mass_matrix(right, MassKind::kVoronoi);
  REQUIRE(Mr.ok());
  CHECK(Mr->coeff(0, 0) == doctest::Approx(0.25));
  CHECK(Mr->coeff(1, 1) == doctest::Approx(0.125));
  // A needle: corner 2 nearly on the segment 0–1 makes an angle near 180°.
  const Mesh needle = test::make({{0, 0, 0}, {1, 0, 0}, {0.5, 1e-9, 0}, {0.5, -1, 0}}, {{0, 1, 2}, {1, 0, 3}});
  auto L = cotan_laplacian(needle);
  REQUIRE(L.ok());
  CHECK(L->clamped_cotangents >= 1);
  CHECK(L->L.toDense().allFinite());
  // Still positive semi-definite: the sliver's three cotangents are scaled together (clamped
  // one by one, to (1e3, 1e3, −1e3), its stiffness had an eigenvalue of −1e3).
  const Eigen::VectorXd ev = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(L->L.toDense(), Eigen::EigenvaluesOnly).eigenvalues();
  CHECK(ev.minCoeff() > -1e-9 * ev.maxCoeff());
  // And a zero-area triangle (three collinear corners) gets its limit, rank one and finite.
  const Mesh cap = test::make({{0, 0, 0}, {1, 0, 0}, {0.25, 0, 0}, {0.5, -1, 0}}, {{0, 1, 2}, {1, 0, 3}});
  auto Lc = cotan_laplacian(cap);
  REQUIRE(Lc.ok());
  CHECK(Lc->L.toDense().allFinite());
  const Eigen::VectorXd evc = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(Lc->L.toDense(), Eigen::EigenvaluesOnly).eigenvalues();
  CHECK(evc.minCoeff() > -1e-9 * evc.maxCoeff());
}

TEST_CASE("bad input to the operators is an error") {
  CHECK_FALSE(cotan_laplacian(Mesh{}).ok());
  Mesh bad = synth::icosphere(1);
  bad.positions(3, 1) = NAN;
  CHECK(cotan_laplacian(bad).status().code() == ErrorCode::kDegenerateInput);
  CHECK_FALSE(mass_matrix(bad).ok());
}
