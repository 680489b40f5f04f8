#include <doctest/doctest.h>

#include <Eigen/Dense>
#include <cmath>
#include <vector>

#include "support/meshes.h"
#include "turnstyle/base/random.h"
#include "turnstyle/mesh/normalize.h"
#include "turnstyle/synth/synthetic.h"

using namespace turnstyle;

TEST_CASE("surface covariance of a sphere is isotropic R²/3") {
  const Mesh s = synth::icosphere(5, 2.0);
  const Eigen::Matrix3d c = surface_covariance(s);
  for (int i = 0; i < 3; ++i) {
    CHECK(c(i, i) == doctest::Approx(4.0 / 3.0).epsilon(2e-3));
    for (int j = 0; j < 3; ++j) {
      if (i != j) CHECK(std::abs(c(i, j)) < 1e-6);
    }
  }
  CHECK(surface_centroid(s).norm() < 1e-9);
}

TEST_CASE("the PCA frame of a capsule finds its long axis, wherever it is posed") {
  const Mesh cap = synth::capsule(0.3, 3.0, 32, 30);
  const auto sim = synth::random_similarity(9);
  const PcaFrame f = pca_frame(synth::transform_mesh(cap, sim));
  const Eigen::Vector3d axis = sim.rotation * Eigen::Vector3d::UnitZ();
  CHECK(std::abs(f.axes.col(0).dot(axis)) == doctest::Approx(1.0).epsilon(1e-9));
  CHECK(f.variances(0) > 10 * f.variances(1));
  CHECK(f.axes.determinant() == doctest::Approx(1.0));
  CHECK((f.centre - sim.apply(Eigen::Vector3d(0, 0, 1.5))).norm() < 1e-9);
}

TEST_CASE("bounding_sphere is minimal: it matches brute force over all support sets") {
  Rng rng(11);
  for (int trial = 0; trial < 20; ++trial) {
    Mesh m;
    const int n = 9;
    m.positions.resize(n, 3);
    for (int i = 0; i < n; ++i) m.positions.row(i) << rng.normal(), rng.normal(), 0.5 * rng.normal();
    m.triangles.resize(3, 3);
    m.triangles << 0, 1, 2, 3, 4, 5, 6, 7, 8;
    const Sphere s = bounding_sphere(m);
    for (int i = 0; i < n; ++i) REQUIRE((m.positions.row(i).transpose() - s.centre).norm() <= s.radius * (1 + 1e-9));
    // Brute force: the smallest sphere through 2 (diametral), 3 or 4 points holding all.
    double best = INFINITY;
    auto holds = [&](const Eigen::Vector3d& c, double r) {
      for (int i = 0; i < n; ++i) {
        if ((m.positions.row(i).transpose() - c).norm() > r * (1 + 1e-9)) return false;
      }
      return true;
    };
    for (int a = 0; a < n; ++a) {
      for (int b = a + 1; b < n; ++b) {
        const Eigen::Vector3d pa = m.positions.row(a), pb = m.positions.row(b);
        const Eigen::Vector3d c = (pa + pb) / 2;
        if (holds(c, (pa - c).norm())) best = std::min(best, (pa - c).norm());
        for (int d = b + 1; d < n; ++d) {
          const Eigen::Vector3d pd = m.positions.row(d);
          const Eigen::Vector3d u = pb - pa, v = pd - pa, w = u.cross(v);
          const Eigen::Vector3d cc = pa + (u.squaredNorm() * v.cross(w) + v.squaredNorm() * w.cross(u)) / (2 * w.squaredNorm());
          if (holds(cc, (cc - pa).norm())) best = std::min(best, (cc - pa).norm());
          for (int e = d + 1; e < n; ++e) {
            const Eigen::Vector3d pe = m.positions.row(e);
            Eigen::Matrix3d A;
            A << 2 * (pb - pa).transpose(), 2 * (pd - pa).transpose(), 2 * (pe - pa).transpose();
            const Eigen::Vector3d rhs(pb.squaredNorm() - pa.squaredNorm(), pd.squaredNorm() - pa.squaredNorm(),
                                      pe.squaredNorm() - pa.squaredNorm());
            const Eigen::Vector3d c4 = A.fullPivLu().solve(rhs);
            if (c4.allFinite() && holds(c4, (c4 - pa).norm())) best = std::min(best, (c4 - pa).norm());
          }
        }
      }
    }
    CHECK(s.radius == doctest::Approx(best).epsilon(1e-9));
  }
}

TEST_CASE("normalize_mesh: unit area or unit radius, and invariant under similarity transforms") {
  const Mesh m = synth::tentacles({0.5, 1.0, 1.5}, 3, 4).mesh;
  const Mesh moved = synth::transform_mesh(m, synth::random_similarity(3, 10.0, 0.2, 5.0));
  auto a = normalize_mesh(m, ScaleMode::kUnitArea);
  auto b = normalize_mesh(moved, ScaleMode::kUnitArea);
  REQUIRE(a.ok());
  REQUIRE(b.ok());
  CHECK(surface_area(a->mesh) == doctest::Approx(1.0));
  CHECK(surface_centroid(b->mesh).norm() < 1e-12);
  CHECK(bounding_sphere(a->mesh).radius == doctest::Approx(bounding_sphere(b->mesh).radius).epsilon(1e-9));
  auto c = normalize_mesh(moved, ScaleMode::kUnitRadius);
  REQUIRE(c.ok());
  CHECK(bounding_sphere(c->mesh).radius == doctest::Approx(1.0));
  const Mesh flat = test::make({{0, 0, 0}, {1, 0, 0}, {2, 0, 0}}, {{0, 1, 2}});
  CHECK(normalize_mesh(flat, ScaleMode::kUnitArea).status().code() == ErrorCode::kDegenerateInput);
}
