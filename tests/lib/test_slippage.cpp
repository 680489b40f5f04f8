#include <doctest/doctest.h>

#include "support/patches.h"
#include "turnstyle/shape/slippage.h"
#include "turnstyle/synth/synthetic.h"

using namespace turnstyle;

namespace {
SlippageClass classify(const Mesh& m, const Eigen::Vector3d& centre, double r, const Eigen::Matrix3d& R = Eigen::Matrix3d::Identity()) {
  Mesh posed = m;
  for (Eigen::Index i = 0; i < posed.num_vertices(); ++i) posed.positions.row(i) = (R * m.positions.row(i).transpose()).transpose();
  auto nb = SurfaceNeighborhoods::build(posed, {200000, 400, 800, 3});
  REQUIRE(nb.ok());
  const Slippage s = slippage(nb->patch(R * centre, r), r);
  REQUIRE(s.ok);
  return s.motion;
}
}  // namespace

TEST_CASE("slippable-motion classes of surfaces with known symmetries, in any pose") {
  for (std::uint64_t seed : {1, 2}) {
    const Eigen::Matrix3d R = synth::random_similarity(seed).rotation;
    CHECK(classify(synth::rectangle(2, 2, 40, 40), {1, 1, 0}, 0.5, R) == SlippageClass::kPlanar);
    CHECK(classify(synth::icosphere(5), {0, 0, 1}, 0.7, R) == SlippageClass::kSpherical);
    CHECK(classify(synth::cylinder(1, 4, 128, 40), {1, 0, 2}, 0.7, R) == SlippageClass::kCylindrical);
    CHECK(classify(test::bulb(160), {1.0, 0, 0}, 0.6, R) == SlippageClass::kRevolved);
    CHECK(classify(test::extruded_wave(120), {0, 0, 0}, 0.8, R) == SlippageClass::kExtruded);
    CHECK(classify(test::helicoid(0.3, 160), {0.7, 0, 0}, 0.4, R) == SlippageClass::kHelical);
    CHECK(classify(test::bumpy(120), {0, 0, 0}, 0.9, R) == SlippageClass::kNone);
  }
}

TEST_CASE("slippage eigen-structure: ascending eigenvalues, shares in [0, 1], names") {
  auto nb = SurfaceNeighborhoods::build(synth::cylinder(1, 4, 64, 20));
  REQUIRE(nb.ok());
  const Slippage s = slippage(nb->patch({1, 0, 2}, 0.7), 0.7);
  REQUIRE(s.ok);
  for (int i = 1; i < 6; ++i) CHECK(s.eigenvalues(i) >= s.eigenvalues(i - 1));
  CHECK(s.translational_share.minCoeff() >= 0.0);
  CHECK(s.translational_share.maxCoeff() <= 1.0 + 1e-12);
  // The cylinder's translation along its axis is slippable: the smallest eigenvector is a translation.
  CHECK(s.translational_share(0) > 0.99);
  CHECK(std::string(slippage_class_name(SlippageClass::kHelical)) == "helical");
  CHECK_FALSE(slippage(Patch{}, 1.0).ok);
}
