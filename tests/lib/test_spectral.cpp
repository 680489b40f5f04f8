#include <doctest/doctest.h>

#include <cmath>
#include <numbers>

#include "turnstyle/spectral/spectral.h"
#include "turnstyle/synth/synthetic.h"

using namespace turnstyle;

namespace {
struct Ops {
  SparseMatrix L, M;
};
Ops ops(const Mesh& m, MassKind kind = MassKind::kVoronoi) { return {cotan_laplacian(m)->L, *mass_matrix(m, kind)}; }

void check_basis(const Ops& o, const Eigenbasis& b) {
  const Eigen::MatrixXd gram = b.vectors.transpose() * (o.M * b.vectors);
  CHECK((gram - Eigen::MatrixXd::Identity(gram.rows(), gram.cols())).cwiseAbs().maxCoeff() < 1e-8);
  for (Eigen::Index i = 0; i < b.size(); ++i) {
    const Eigen::VectorXd r = o.L * b.vectors.col(i) - b.values(i) * (o.M * b.vectors.col(i));
    REQUIRE(r.norm() < 1e-7 * (1 + b.values(i)) * (o.M * b.vectors.col(i)).norm() + 1e-9);
    if (i > 0) REQUIRE(b.values(i) >= b.values(i - 1));
  }
}
}  // namespace

TEST_CASE("unit icosphere: eigenvalues l(l+1) with multiplicity 2l+1, converging at order ≥ 1.5") {
  std::vector<double> errors;
  for (int level : {3, 4, 5}) {
    const Ops o = ops(synth::icosphere(level));
    EigenOptions opt;
    opt.k = 49;  // l ≤ 6
    auto b = laplace_eigenpairs(o.L, o.M, opt);
    REQUIRE(b.ok());
    check_basis(o, *b);
    CHECK(b->zero_modes == 1);
    double worst = 0;
    int i = 0;
    for (int l = 0; l <= 6; ++l) {
      for (int m = 0; m < 2 * l + 1; ++m, ++i) worst = std::max(worst, std::abs(b->values(i) - l * (l + 1)) / std::max(1, l * (l + 1)));
    }
    CAPTURE(level);
    CHECK(worst < 0.1);
    errors.push_back(worst);
    // φ₀ is constant.
    CHECK((b->vectors.col(0).array() - b->vectors(0, 0)).abs().maxCoeff() < 1e-8);
  }
  // Each level halves the edge length: order = log2(e_l / e_{l+1}).
  CHECK(std::log2(errors[0] / errors[1]) >= 1.5);
  CHECK(std::log2(errors[1] / errors[2]) >= 1.5);
}

TEST_CASE("flat a × b rectangle: the Neumann spectrum π²(p²/a² + q²/b²)") {
  const double a = 2.0, b = 1.0;
  const Ops o = ops(synth::rectangle(a, b, 80, 40));
  std::vector<double> exact;
  for (int p = 0; p < 10; ++p) {
    for (int q = 0; q < 10; ++q) exact.push_back(M_PI * M_PI * (p * p / (a * a) + q * q / (b * b)));
  }
  std::sort(exact.begin(), exact.end());
  EigenOptions opt;
  opt.k = 20;
  auto e = laplace_eigenpairs(o.L, o.M, opt);
  REQUIRE(e.ok());
  check_basis(o, *e);
  for (int i = 1; i < 20; ++i) CHECK(e->values(i) == doctest::Approx(exact[static_cast<std::size_t>(i)]).epsilon(0.01));
}

TEST_CASE("band mode agrees with a single solve on the overlap and with its inertia count") {
  const Ops o = ops(synth::tentacles({0.7, 1.1, 1.5, 1.9}, 4, 3).mesh);
  EigenOptions single;
  single.k = 60;
  auto s = laplace_eigenpairs(o.L, o.M, single);
  REQUIRE(s.ok());
  EigenOptions many;
  many.k = 150;
  many.window = 30;
  auto band = laplace_eigenpairs(o.L, o.M, many);
  REQUIRE(band.ok());
  CHECK(band->stats.windows >= 4);
  // The inertia-count bracket is pulled in near the 150th eigenvalue (slack max(2, k/64) = 2):
  // the bracket from Weyl's law alone counted 181 pairs here.
  CHECK(band->stats.computed >= 150);
  CHECK(band->stats.computed <= 150 + 4 * 2);
  check_basis(o, *band);
  for (int i = 0; i < 60; ++i) CHECK(band->values(i) == doctest::Approx(s->values(i)).epsilon(1e-8));
  // Same eigenvectors up to sign on the simple eigenvalues.
  for (int i = 1; i < 60; ++i) CHECK(std::abs(band->vectors.col(i).dot(o.M * s->vectors.col(i))) == doctest::Approx(1.0).epsilon(1e-6));
  const double top = band->values(149);
  CHECK(*count_eigenvalues_below(o.L, o.M, top * (1 + 1e-9)) == 150);
  auto below = laplace_eigenpairs_below(o.L, o.M, top * (1 + 1e-9));
  REQUIRE(below.ok());
  CHECK(below->size() == 150);
}

TEST_CASE("several components give several zero eigenvalues, reported") {
  const Mesh two = concatenate(synth::icosphere(3), synth::transform_mesh(synth::icosphere(2), {Eigen::Matrix3d::Identity(), {5, 0, 0}, 1.0}));
  const Ops o = ops(two);
  EigenOptions opt;
  opt.k = 6;
  auto b = laplace_eigenpairs(o.L, o.M, opt);
  REQUIRE(b.ok());
  CHECK(b->zero_modes == 2);
  check_basis(o, *b);
  // The null space exactly: one M-normalized constant per component, eigenvalue ~0.
  const Eigen::Index first = synth::icosphere(3).num_vertices();
  for (int z = 0; z < 2; ++z) {
    CHECK(std::abs(b->values(z)) < 1e-12);
    const Eigen::VectorXd phi = b->vectors.col(z);
    const auto a = phi.head(first), c = phi.tail(phi.size() - first);
    CHECK(a.maxCoeff() - a.minCoeff() < 1e-14);
    CHECK(c.maxCoeff() - c.minCoeff() < 1e-14);
    CHECK(std::min(a.cwiseAbs().maxCoeff(), c.cwiseAbs().maxCoeff()) == 0.0);  // each lives on one component
  }
}

TEST_CASE("bad k, bad operators and corrupted files are errors, not exceptions") {
  const Ops o = ops(synth::icosphere(2));
  EigenOptions opt;
  opt.k = 0;
  CHECK(laplace_eigenpairs(o.L, o.M, opt).status().code() == ErrorCode::kInvalidArgument);
  opt.k = static_cast<int>(o.L.rows());
  CHECK(laplace_eigenpairs(o.L, o.M, opt).status().code() == ErrorCode::kInvalidArgument);
  Limits small;
  small.max_eigenpairs = 10;
  opt.k = 20;
  CHECK(laplace_eigenpairs(o.L, o.M, opt, small).status().code() == ErrorCode::kLimitExceeded);
  Mesh nan = synth::icosphere(2);
  nan.positions(0, 0) = NAN;
  CHECK_FALSE(mesh_eigenbasis(nan).ok());
  SparseMatrix zero_mass = o.M;
  zero_mass.coeffRef(3, 3) = 0.0;
  opt.k = 5;
  CHECK(laplace_eigenpairs(o.L, zero_mass, opt).status().code() == ErrorCode::kDegenerateInput);
  // One restart of a minimal Krylov space cannot converge 40 pairs: an error that says so.
  // The same request with the default restart budget converges, so the budget is what failed.
  EigenOptions tight;
  tight.k = 40;
  tight.ncv = 41;
  tight.max_iterations = 1;
  auto nc = laplace_eigenpairs(o.L, o.M, tight);
  REQUIRE_FALSE(nc.ok());
  CHECK(nc.status().code() == ErrorCode::kNotConverged);
  CHECK(nc.status().message().find("converged in 1 restarts") != std::string::npos);
  tight.max_iterations = EigenOptions{}.max_iterations;
  CHECK(laplace_eigenpairs(o.L, o.M, tight).ok());

  EigenOptions fine;
  fine.k = 10;
  auto b = laplace_eigenpairs(o.L, o.M, fine);
  REQUIRE(b.ok());
  auto bytes = serialize(*b);
  auto back = deserialize_eigenbasis(bytes);
  REQUIRE(back.ok());
  CHECK(back->values == b->values);
  CHECK(back->vectors == b->vectors);
  bytes[50] ^= 0x10;
  CHECK(deserialize_eigenbasis(bytes).status().code() == ErrorCode::kCorrupted);
  bytes.resize(30);
  CHECK_FALSE(deserialize_eigenbasis(bytes).ok());
}

TEST_CASE("block Lanczos and Spectra's single-vector Lanczos give the same eigenpairs") {
  // 6k vertices: above the size where block Lanczos takes over.
  const Ops o = ops(synth::bumpy_sphere(6000, 4));
  for (int k : {30, 120}) {  // one shift, and band mode
    CAPTURE(k);
    EigenOptions block, single;
    block.k = single.k = k;
    single.block_lanczos = false;
    auto a = laplace_eigenpairs(o.L, o.M, block);
    auto b = laplace_eigenpairs(o.L, o.M, single);
    REQUIRE(a.ok());
    REQUIRE(b.ok());
    check_basis(o, *a);
    CHECK(a->stats.solves != b->stats.solves);  // really two different solvers
    for (Eigen::Index i = 0; i < k; ++i) {
      CHECK(a->values(i) == doctest::Approx(b->values(i)).epsilon(1e-9));
      // The same eigenvector up to sign where the eigenvalue is simple.
      const bool simple = (i == 0 || a->values(i) - a->values(i - 1) > 1e-4 * a->values(i)) &&
                          (i + 1 == k || a->values(i + 1) - a->values(i) > 1e-4 * a->values(i));
      if (simple && i > 0) CHECK(std::abs(a->vectors.col(i).dot(o.M * b->vectors.col(i))) == doctest::Approx(1.0).epsilon(1e-6));
    }
  }
}

TEST_CASE("float32 storage: the same eigenpairs, the vectors rounded to single precision, no double copy") {
  const Ops o = ops(synth::bumpy_sphere(6000, 4));
  for (int k : {30, 120}) {  // one shift, and band mode
    CAPTURE(k);
    EigenOptions d, f;
    d.k = f.k = k;
    f.float_vectors = true;
    auto a = laplace_eigenpairs(o.L, o.M, d);
    auto b = laplace_eigenpairs(o.L, o.M, f);
    REQUIRE(a.ok());
    REQUIRE(b.ok());
    CHECK(b->vectors.size() == 0);
    REQUIRE(b->vectors_f32.rows() == o.L.rows());
    REQUIRE(b->vectors_f32.cols() == k);
    CHECK(b->vertices() == o.L.rows());
    CHECK(b->zero_modes == 1);
    for (Eigen::Index i = 0; i < k; ++i) CHECK(b->values(i) == doctest::Approx(a->values(i)).epsilon(1e-12));
    const Eigen::MatrixXd widened = b->vectors_f32.cast<double>();
    const double scale = a->vectors.cwiseAbs().maxCoeff();
    CHECK((widened - a->vectors).cwiseAbs().maxCoeff() < 1e-5 * scale);
    CHECK((widened - a->vectors).cwiseAbs().maxCoeff() > 0);  // really rounded
    const Eigen::MatrixXd gram = widened.transpose() * (o.M * widened);
    CHECK((gram - Eigen::MatrixXd::Identity(k, k)).cwiseAbs().maxCoeff() < 1e-5);
    CHECK((b->vector(7) - widened.col(7)).norm() == 0);
    // Written widened to double, read back as double.
    auto back = deserialize_eigenbasis(serialize(*b));
    REQUIRE(back.ok());
    CHECK(back->vectors == widened);
    CHECK(back->values == b->values);
  }
}
