#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>

#include "turnstyle/base/random.h"
#include "turnstyle/mesh/sampling.h"
#include "turnstyle/shape/descriptors.h"
#include "turnstyle/shape/local_shape.h"
#include "turnstyle/synth/synthetic.h"

using namespace turnstyle;

TEST_CASE("PointIndex radius search equals brute force, with either split, also on points with many equal coordinates") {
  Rng rng(3);
  Eigen::Matrix<double, Eigen::Dynamic, 3> normal(5000, 3), lattice(5000, 3);
  for (Eigen::Index i = 0; i < normal.rows(); ++i) normal.row(i) << rng.normal(), rng.normal(), rng.normal();
  // A lattice of a few values per axis, one axis constant: sampled medians with no point below.
  for (Eigen::Index i = 0; i < lattice.rows(); ++i) lattice.row(i) << static_cast<double>(rng.below(3)), 0.5, 0.25 * static_cast<double>(rng.below(9));
  for (const auto* p : {&normal, &lattice}) {
    for (const PointIndex::Split split : {PointIndex::Split::kMedian, PointIndex::Split::kSampledMedian}) {
      const PointIndex index(*p, split);
      for (int q = 0; q < 50; ++q) {
        const Eigen::Vector3d c(rng.normal(), rng.normal(), rng.normal());
        const double r = rng.uniform(0.1, 1.5);
        std::vector<std::int32_t> got;
        index.radius_search(c, r, got);
        std::sort(got.begin(), got.end());
        std::vector<std::int32_t> want;
        for (Eigen::Index i = 0; i < p->rows(); ++i) {
          if ((p->row(i).transpose() - c).norm() <= r) want.push_back(static_cast<std::int32_t>(i));
        }
        REQUIRE(got == want);
        // count_within: the same count, stopped at the limit.
        for (const int limit : {1, 6, 100000}) CHECK(index.count_within(c, r, limit) == std::min<int>(limit, static_cast<int>(want.size())));
      }
      CHECK(index.count_within(Eigen::Vector3d::Zero(), 1.0, 0) == 0);
    }
  }
}

namespace {
/// A triangle whose corners are collinear: zero area.
Mesh test_flat_triangle() {
  Mesh m;
  m.positions.resize(3, 3);
  m.positions << 0, 0, 0, 1, 0, 0, 2, 0, 0;
  m.triangles.resize(1, 3);
  m.triangles << 0, 1, 2;
  return m;
}

/// `mesh` with a zero-area triangle appended (its last face).
Mesh test_flat_triangle_and(const Mesh& mesh) { return concatenate(mesh, test_flat_triangle()); }

/// Mean absolute curvature error over base points of the mesh's own vertices.
std::pair<double, double> curvature_error(const Mesh& m, double r, double kmin, double kmax, int points,
                                          const std::function<bool(const Eigen::Vector3d&)>& use) {
  auto nb = SurfaceNeighborhoods::build(m, {400000, 200, 400, 5});
  REQUIRE(nb.ok());
  double emin = 0, emax = 0;
  int n = 0;
  const Eigen::Index step = std::max<Eigen::Index>(1, m.num_vertices() / (3 * points));
  for (Eigen::Index v = 0; v < m.num_vertices() && n < points; v += step) {
    const Eigen::Vector3d c = m.positions.row(v).transpose();
    if (!use(c)) continue;
    const Curvatures k = fit_curvatures(nb->patch(c, r, static_cast<std::uint64_t>(v)), c);
    REQUIRE(k.ok);
    emin += std::abs(k.min - kmin);
    emax += std::abs(k.max - kmax);
    ++n;
  }
  REQUIRE(n > 5);
  return {emin / n, emax / n};
}
}  // namespace

TEST_CASE("curvature by quadric fitting: sphere 1/R, cylinder (0, 1/R), plane 0 — errors shrink with resolution") {
  const double R = 2.0;
  auto all = [](const Eigen::Vector3d&) { return true; };
  double previous = INFINITY;
  for (int level : {3, 4, 5, 6}) {
    const auto [emin, emax] = curvature_error(synth::icosphere(level, R), 0.3 * R, 1 / R, 1 / R, 40, all);
    CAPTURE(level);
    CHECK(emin + emax < previous);
    previous = emin + emax;
  }
  CHECK(previous < 0.01 / R);
  previous = INFINITY;
  for (int around : {16, 32, 64, 128}) {
    const Mesh cyl = synth::cylinder(R, 8, around, 40);
    const auto [emin, emax] = curvature_error(cyl, 0.3 * R, 0.0, 1 / R, 40,
                                              [](const Eigen::Vector3d& c) { return c.z() > 2 && c.z() < 6; });
    CAPTURE(around);
    CHECK(emin + emax < previous);
    previous = emin + emax;
  }
  CHECK(previous < 0.02 / R);
  const auto [pmin, pmax] = curvature_error(synth::rectangle(4, 4, 20, 20), 0.5, 0.0, 0.0, 20,
                                            [](const Eigen::Vector3d& c) { return c.x() > 1 && c.x() < 3 && c.y() > 1 && c.y() < 3; });
  CHECK(pmin + pmax < 1e-9);
}

TEST_CASE("a patch too small for the dense sampling is drawn on the triangles, uniform in the ball, also on slivers") {
  // 1000 dense samples on 16 units of area: a ball of radius 0.2 expects 8, under half the 64
  // wanted, so the patch is drawn on the triangles themselves. On two large triangles and on
  // 80 slivers of aspect 40 the points must lie in the ball and on the surface, and be uniform
  // there: mean at the centre, mean squared distance r²/2 (a flat disc).
  const double r = 0.2;
  for (const int strips : {1, 40}) {  // two triangles; 80 slivers
    CAPTURE(strips);
    auto nb = SurfaceNeighborhoods::build(synth::rectangle(4, 4, 1, strips), {1000, 64, 96, 3});
    REQUIRE(nb.ok());
    for (const Eigen::Vector3d& c : {Eigen::Vector3d(2, 2, 0), Eigen::Vector3d(1.3, 2.71, 0)}) {
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      double squared = 0;
      int count = 0;
      for (std::uint64_t salt = 0; salt < 40; ++salt) {
        const Patch p = nb->patch(c, r, salt);
        REQUIRE(p.points.rows() == 64);
        for (Eigen::Index i = 0; i < p.points.rows(); ++i) {
          const Eigen::Vector3d q = p.points.row(i).transpose();
          REQUIRE((q - c).norm() <= r * (1 + 1e-12));
          REQUIRE(std::abs(q.z()) < 1e-12);
          REQUIRE(std::abs(p.normals(i, 2)) == doctest::Approx(1.0));
          mean += q;
          squared += (q - c).squaredNorm();
          ++count;
        }
      }
      CHECK((mean / count - c).norm() < 0.01);
      CHECK(squared / count == doctest::Approx(r * r / 2).epsilon(0.05));
    }
  }
  // On a curved surface of large triangles (an icosahedron), every point lies on one of them.
  const Mesh ico = synth::icosphere(0);
  auto nb = SurfaceNeighborhoods::build(ico, {1000, 64, 96, 5});
  REQUIRE(nb.ok());
  const Eigen::Vector3d c = ico.positions.row(0).transpose();  // a vertex: five faces meet there
  const Patch p = nb->patch(c, 0.15, 1);
  REQUIRE(p.points.rows() == 64);
  for (Eigen::Index i = 0; i < p.points.rows(); ++i) {
    const Eigen::Vector3d q = p.points.row(i).transpose();
    bool on_face = false;
    for (Eigen::Index f = 0; f < ico.num_faces() && !on_face; ++f) {
      const Eigen::Vector3d a = ico.positions.row(ico.triangles(f, 0)).transpose(), b = ico.positions.row(ico.triangles(f, 1)).transpose(),
                            d = ico.positions.row(ico.triangles(f, 2)).transpose();
      const Eigen::Vector3d n = (b - a).cross(d - a).normalized();
      on_face = std::abs(n.dot(q - a)) < 1e-12 && (b - a).cross(q - a).dot(n) >= -1e-12 && (d - b).cross(q - b).dot(n) >= -1e-12 &&
                (a - d).cross(q - d).dot(n) >= -1e-12;
    }
    CAPTURE(i);
    CHECK(on_face);
  }
}

TEST_CASE("a radius the mesh does not resolve is measured on the smallest larger ball that holds six vertices") {
  // On a level-4 icosphere (edge ≈ 0.06) the balls of radius 0.01 and 0.04 hold 0 to 3 mesh
  // vertices: there the surface is a few facets. Each radius is measured on a ball grown until
  // it holds six, and κ·r is reported at the radius asked for — on the unit sphere κ = 1
  // whatever the ball, so κ_max·r must be r at every radius, also the grown ones.
  const Mesh sphere = synth::icosphere(4);
  auto nb = SurfaceNeighborhoods::build(sphere, {20000, 64, 96, 2});
  REQUIRE(nb.ok());
  auto bases = sample_surface(sphere, 60, 4);
  REQUIRE(bases.ok());
  int grown = 0, as_asked = 0;
  for (Eigen::Index b = 0; b < bases->positions.rows(); ++b) {
    const Eigen::Vector3d base = bases->positions.row(b).transpose();
    const LocalDescriptors d = local_descriptors(*nb, base, 1.0, static_cast<std::uint64_t>(b));
    for (std::size_t ri = 0; ri < kDescriptorRadii.size(); ++ri) {
      const double r = kDescriptorRadii[ri];
      int inside = 0;
      for (Eigen::Index v = 0; v < sphere.positions.rows(); ++v) inside += (sphere.positions.row(v).transpose() - base).norm() <= r;
      CHECK(nb->resolves(base, r, kMinPatchVertices) == (inside >= kMinPatchVertices));
      (inside >= kMinPatchVertices ? as_asked : grown) += 1;
      const int o = static_cast<int>(ri) * 5;
      CAPTURE(r);
      CHECK(d(o + 1) == doctest::Approx(r).epsilon(0.1));
      CHECK(d(o) == doctest::Approx(r).epsilon(0.1));
    }
  }
  CHECK(grown > 60);
  CHECK(as_asked > 60);
  // An icosahedron (12 vertices) resolves no ball up to the largest radius around a face's
  // centre: nothing is measured there.
  const Mesh ico = synth::icosphere(0);
  auto coarse = SurfaceNeighborhoods::build(ico, {2000, 64, 96, 2});
  REQUIRE(coarse.ok());
  const Eigen::Vector3d centre =
      (ico.positions.row(ico.triangles(0, 0)) + ico.positions.row(ico.triangles(0, 1)) + ico.positions.row(ico.triangles(0, 2))).transpose() / 3.0;
  CHECK(local_descriptors(*coarse, centre, 1.0).array().isNaN().all());
}

TEST_CASE("covariance eigenvalues of a flat disc patch are (r²/4, r²/4, 0)") {
  auto nb = SurfaceNeighborhoods::build(synth::rectangle(4, 4, 40, 40), {400000, 3000, 4000, 9});
  REQUIRE(nb.ok());
  const double r = 0.7;
  const Eigen::Vector3d ev = covariance_eigenvalues(nb->patch({2, 2, 0}, r), r);
  CHECK(ev(0) == doctest::Approx(0.25).epsilon(0.05));
  CHECK(ev(1) == doctest::Approx(0.25).epsilon(0.05));
  CHECK(std::abs(ev(2)) < 1e-12);
}

TEST_CASE("soft histograms sum to one, are smooth and skip NaNs") {
  const std::vector<double> v = {0.5, NAN, 0.5};
  const Eigen::VectorXd h = soft_histogram(v, 0.0, 1.0, 10, 1.0);
  CHECK(h.sum() == doctest::Approx(1.0));
  CHECK(h(5) == doctest::Approx(h(4)));  // 0.5 is the edge between bins 4 and 5
  CHECK(h(3) > 0.0);
  CHECK(h(3) < h(4));
  CHECK(soft_histogram(std::vector<double>{}, 0, 1, 8).sum() == 0.0);
  const Eigen::VectorXd edge = soft_histogram(std::vector<double>{5.0}, 0.0, 1.0, 10);  // clamped into range
  CHECK(edge(9) > 0.5);
  CHECK(descriptor_name(0) == "curvature_min@0.01");
  CHECK(descriptor_name(kLocalDescriptors - 1) == "slippage_tshare5@0.16");
  CHECK(descriptor_name(kD2Descriptor) == "d2");
}

namespace {
double total_distance(const DescriptorSet& a, const DescriptorSet& b, const Eigen::MatrixXd& error) {
  double d = 0;
  for (int k = 0; k < kDescriptorCount; ++k) d += descriptor_distance(a, b, k, error);
  return d;
}
DescriptorOptions small_options(std::uint64_t seed) {
  DescriptorOptions o;
  o.base_points = 300;
  o.d2_pairs = 5000;
  o.neighborhoods.dense_samples = 60000;
  o.seed = seed;
  return o;
}
}  // namespace

TEST_CASE("descriptors are invariant: a moved, scaled, re-meshed copy is nearer than any other family") {
  struct Family {
    Mesh original, copy;
  };
  const auto pose = [](std::uint64_t s) { return synth::random_similarity(s, 5.0, 0.3, 3.0); };
  const Family families[] = {
      {synth::capsule(0.4, 2.0, 48, 24), synth::transform_mesh(synth::capsule(0.4, 2.0, 64, 40), pose(1))},
      {synth::uv_torus(1.0, 0.35, 64, 24), synth::transform_mesh(synth::uv_torus(1.0, 0.35, 90, 30), pose(2))},
      {synth::tentacles({0.8, 1.2, 1.6}, 4, 5).mesh, synth::transform_mesh(synth::tentacles({0.8, 1.2, 1.6}, 5, 5).mesh, pose(3))},
      {synth::box({1.0, 1.5, 2.0}, 12), synth::transform_mesh(synth::box({1.0, 1.5, 2.0}, 20), pose(4))},
  };
  std::vector<DescriptorSet> original, copy;
  for (std::size_t i = 0; i < std::size(families); ++i) {
    auto a = compute_descriptors(families[i].original, small_options(10 + i));
    auto b = compute_descriptors(families[i].copy, small_options(20 + i));
    REQUIRE(a.ok());
    REQUIRE(b.ok());
    original.push_back(*a);
    copy.push_back(*b);
  }
  auto error = measurement_error(original);
  REQUIRE(error.ok());
  for (std::size_t i = 0; i < original.size(); ++i) {
    const double own = total_distance(original[i], copy[i], *error);
    CAPTURE(i);
    for (std::size_t j = 0; j < original.size(); ++j) {
      if (j != i) CHECK(own < total_distance(original[i], copy[j], *error));
    }
    // Two samplings of one shape are closer than two different shapes.
    const double samplings = (original[i].first - original[i].second).cwiseAbs().sum();
    for (std::size_t j = 0; j < original.size(); ++j) {
      if (j != i) CHECK(samplings < (original[i].mean() - original[j].mean()).cwiseAbs().sum());
    }
  }
}

TEST_CASE("a DescriptorSet round-trips through its binary form, and a damaged one is refused") {
  auto set = compute_descriptors(synth::icosphere(3), small_options(1));
  REQUIRE(set.ok());
  auto bytes = serialize(*set);
  auto back = deserialize_descriptor_set(bytes);
  REQUIRE(back.ok());
  CHECK(back->first == set->first);
  CHECK(back->second == set->second);
  auto flipped = bytes;
  flipped[100] ^= 1;
  CHECK(deserialize_descriptor_set(flipped).status().code() == ErrorCode::kCorrupted);
  auto truncated = bytes;
  truncated.resize(bytes.size() - 9);
  CHECK(deserialize_descriptor_set(truncated).status().code() == ErrorCode::kParseError);
  auto version = bytes;
  version[4] = 9;
  CHECK(deserialize_descriptor_set(version).status().code() == ErrorCode::kUnsupported);
  CHECK_FALSE(deserialize_descriptor_set(std::span<const std::uint8_t>{}).ok());
  CHECK_FALSE(compute_descriptors(Mesh{}).ok());
  DescriptorOptions bad;
  bad.bins = 1;
  CHECK(compute_descriptors(synth::icosphere(2), bad).status().code() == ErrorCode::kInvalidArgument);
}

TEST_CASE("ShapeDNA is scale-invariant, follows Weyl's law, and tells shapes apart") {
  auto dna = [](const Mesh& m) {
    EigenOptions o;
    o.k = 31;
    auto b = mesh_eigenbasis(m, o);
    REQUIRE(b.ok());
    auto d = shape_dna(*b, surface_area(m), 30);
    REQUIRE(d.ok());
    return *d;
  };
  const Mesh t = synth::tentacles({0.8, 1.4}, 4, 2).mesh;
  const Eigen::VectorXd a = dna(t), b = dna(synth::transform_mesh(t, synth::random_similarity(5, 3.0, 0.3, 4.0)));
  CHECK((a - b).cwiseAbs().maxCoeff() < 1e-6 * a.maxCoeff());
  const Eigen::VectorXd sphere = dna(synth::icosphere(4));
  CHECK(sphere(29) / 30.0 == doctest::Approx(1.0).epsilon(0.25));  // λ̃ᵢ ≈ i
  CHECK(shape_dna_distance(a, b) < 0.01 * shape_dna_distance(a, sphere));
  Eigenbasis tiny;
  tiny.values = Eigen::VectorXd::Zero(2);
  CHECK_FALSE(shape_dna(tiny, 1.0, 5).ok());
}

TEST_CASE("surface samples lie on the face std::upper_bound picks from the cumulative areas, never on a zero-area face") {
  // A fan whose face areas fall by halves down to 2⁻⁶⁰ (most picks in a few faces), every
  // third face of zero area (repeated cumulative values), and an icosphere's even faces.
  Mesh fan;
  const int blades = 90;
  fan.positions.resize(blades + 2, 3);
  fan.positions.row(0) << 0, 0, 0;
  for (int i = 0; i <= blades; ++i) fan.positions.row(i + 1) << std::cos(0.03 * i), std::sin(0.03 * i), 0;
  fan.triangles.resize(blades, 3);
  for (int i = 0; i < blades; ++i) {
    fan.triangles.row(i) << 0, i + 1, i % 3 == 2 ? i + 1 : i + 2;  // a repeated index: zero area
    fan.positions.row(i + 2) *= std::ldexp(1.0, -i / 3);  // areas by halves, three blades at a time
  }
  for (const Mesh& mesh : {fan, synth::icosphere(4), test_flat_triangle_and(synth::icosphere(1))}) {
    const Eigen::VectorXd areas = face_areas(mesh);
    std::vector<double> cumulative;
    double total = 0;
    for (Eigen::Index f = 0; f < areas.size(); ++f) cumulative.push_back(total += areas(f));
    const std::uint64_t seed = 29;
    auto samples = sample_surface(mesh, 20000, seed);
    REQUIRE(samples.ok());
    Rng rng(seed);  // the draws sample_surface makes: a face, then two barycentric numbers
    int mismatched = 0, on_zero_area = 0;
    for (std::size_t s = 0; s < samples->faces.size(); ++s) {
      const double pick = rng.uniform() * total;
      const auto expected = std::min<std::ptrdiff_t>(std::upper_bound(cumulative.begin(), cumulative.end(), pick) - cumulative.begin(),
                                                     areas.size() - 1);
      rng.uniform();
      rng.uniform();
      mismatched += samples->faces[s] != expected;
      on_zero_area += !(areas(samples->faces[s]) > 0);
    }
    CHECK(mismatched == 0);
    CHECK(on_zero_area == 0);
  }
}

TEST_CASE("a surface sampler's draws are sample_surface's, any seed and count, from one face table") {
  for (const Mesh& mesh : {synth::icosphere(3), test_flat_triangle_and(synth::icosphere(1))}) {
    auto sampler = SurfaceSampler::build(mesh);
    REQUIRE(sampler.ok());
    for (std::uint64_t seed : {1u, 7u, 1234u}) {
      for (std::int64_t count : {0, 7, 5000}) {
        const SurfaceSamples drawn = sampler->sample(count, seed);
        auto truth = sample_surface(mesh, count, seed);
        REQUIRE(truth.ok());
        CHECK(drawn.faces == truth->faces);
        CHECK(drawn.positions == truth->positions);
        CHECK(drawn.normals == truth->normals);
      }
    }
  }
  CHECK(SurfaceSampler::build(test_flat_triangle()).status().code() == ErrorCode::kDegenerateInput);
}

TEST_CASE("a patch with room for every hit holds exactly the dense samples within its radius, in their order") {
  // One level (the dense sampling is under 4 × target_points), max_points above every hit: the
  // patch is the samples within r, ascending, as brute force finds them. 2 000 and 100 000
  // samples: indices of two and of three bytes.
  const Mesh sphere = synth::icosphere(3);
  struct Case {
    NeighborhoodOptions options;
    double r;
  };
  for (const Case& c : {Case{{2000, 600, 4000, 3}, 1.4}, Case{{100000, 30000, 60000, 4}, 1.0}}) {
    auto nb = SurfaceNeighborhoods::build(sphere, c.options);
    REQUIRE(nb.ok());
    auto dense = sample_surface(sphere, c.options.dense_samples, c.options.seed);
    REQUIRE(dense.ok());
    const Eigen::Vector3d centre = sphere.positions.row(5).transpose();
    std::vector<Eigen::Index> inside;
    for (Eigen::Index i = 0; i < dense->positions.rows(); ++i) {
      if ((dense->positions.row(i).transpose() - centre).squaredNorm() <= c.r * c.r) inside.push_back(i);
    }
    REQUIRE(static_cast<int>(inside.size()) >= c.options.target_points / 2);
    const Patch patch = nb->patch(centre, c.r, 11);
    REQUIRE(patch.points.rows() == static_cast<Eigen::Index>(inside.size()));
    int differ = 0;
    for (std::size_t k = 0; k < inside.size(); ++k) {
      differ += patch.points.row(static_cast<Eigen::Index>(k)) != dense->positions.row(inside[k]);
      differ += patch.normals.row(static_cast<Eigen::Index>(k)) != dense->normals.row(inside[k]);
    }
    CHECK(differ == 0);
  }
}

TEST_CASE("sampling and neighbourhoods refuse bad input") {
  CHECK(sample_surface(synth::icosphere(1), -1, 1).status().code() == ErrorCode::kInvalidArgument);
  const Mesh flat = test_flat_triangle();
  CHECK(sample_surface(flat, 10, 1).status().code() == ErrorCode::kDegenerateInput);
  CHECK_FALSE(sample_surface(Mesh{}, 10, 1).ok());
  NeighborhoodOptions bad;
  bad.target_points = 2;
  CHECK(SurfaceNeighborhoods::build(synth::icosphere(2), bad).status().code() == ErrorCode::kInvalidArgument);
  // A dense sampling under 4 × target_points is one level, not none (patch() indexed an empty list).
  auto small = SurfaceNeighborhoods::build(synth::icosphere(2), {64, 64, 96, 1});
  REQUIRE(small.ok());
  CHECK(small->patch({0, 0, 1}, 0.3).points.rows() > 0);
  CHECK(soft_histogram(std::vector<double>{0.5}, 1.0, 0.0, 8).sum() == 0.0);  // empty range
}

TEST_CASE("descriptors: the distances of all descriptors at once equal each descriptor's, with and without the measurement error") {
  Rng rng(8);
  auto random_set = [&] {
    DescriptorSet d;
    d.bins = 12;
    d.first = Eigen::MatrixXd::NullaryExpr(kDescriptorCount, 12, [&] { return rng.uniform(); });
    d.second = Eigen::MatrixXd::NullaryExpr(kDescriptorCount, 12, [&] { return rng.uniform(); });
    return d;
  };
  const DescriptorSet a = random_set(), b = random_set();
  const Eigen::MatrixXd error = Eigen::MatrixXd::NullaryExpr(kDescriptorCount, 12, [&] { return 0.3 * rng.uniform(); });
  for (const Eigen::MatrixXd& e : {Eigen::MatrixXd(), error}) {
    const Eigen::VectorXd all = descriptor_distances(a, b, e);
    REQUIRE(all.size() == kDescriptorCount);
    for (int k = 0; k < kDescriptorCount; ++k) CHECK(all(k) == doctest::Approx(descriptor_distance(a, b, k, e)).epsilon(1e-12));
  }
  CHECK(descriptor_distances(a, b, error).sum() < descriptor_distances(a, b, {}).sum());  // the error is subtracted
  CHECK(descriptor_distances(a, a, {}).norm() == 0.0);
}

TEST_CASE("the histogram grid: values rounded to multiples of 1/65535 in [0, 1], idempotent, and computed histograms lie on it") {
  Eigen::MatrixXd m(2, 4);
  m << 0.0, 1.0, 0.3, -0.2, 1.7, 1.0 / 3.0, 2.0e-6, 1.2e-5;
  CHECK_FALSE(on_histogram_grid(m));
  const Eigen::MatrixXd g = round_to_histogram_grid(m);
  CHECK(on_histogram_grid(g));
  CHECK(round_to_histogram_grid(g) == g);  // idempotent
  CHECK(g(0, 0) == 0.0);
  CHECK(g(0, 1) == 1.0);
  CHECK(g(0, 3) == 0.0);  // clamped into [0, 1]
  CHECK(g(1, 0) == 1.0);
  CHECK(g(1, 2) == 0.0);  // below half a step
  CHECK(g(1, 3) == 1.0 / kHistogramGrid);  // above half a step
  CHECK((g - m.cwiseMax(0.0).cwiseMin(1.0)).cwiseAbs().maxCoeff() <= 0.5 / kHistogramGrid + 1e-15);
  Eigen::MatrixXd with_nan = g;
  with_nan(0, 2) = std::nan("");
  CHECK(std::isnan(round_to_histogram_grid(with_nan)(0, 2)));  // NaN stays NaN, and is not on the grid
  CHECK_FALSE(on_histogram_grid(with_nan));
  DescriptorOptions o;
  o.base_points = 60;
  o.d2_pairs = 500;
  o.threads = 1;
  auto set = compute_descriptors(synth::icosphere(2), o);
  REQUIRE(set.ok());
  CHECK(on_histogram_grid(set->first));
  CHECK(on_histogram_grid(set->second));
  CHECK(set->first.row(kD2Descriptor).sum() == doctest::Approx(1.0).epsilon(1e-3));
}
