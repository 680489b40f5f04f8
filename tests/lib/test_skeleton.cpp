// Joint/bone skeletons and segmentations of §5.5 on shapes whose answer is known: a sphere
// (one joint, nothing else), tentacles with k tips (k bones ending at the tips, k + 1
// segments), unchanged under rigid motion, scaling and vertex noise.
#include <doctest/doctest.h>

#include <map>
#include <set>

#include "support/adf_basis.h"
#include "turnstyle/reeb/skeleton.h"
#include "turnstyle/spectral/diffusion.h"
#include "turnstyle/spectral/laplacian.h"
#include "turnstyle/synth/synthetic.h"

using namespace turnstyle;

namespace {

Result<Skeleton> skeleton_of(const Mesh& m, const SkeletonOptions& o) {
  TS_ASSIGN_OR_RETURN(auto basis, testing::adf_basis_of(m, o.t / std::pow(2.0, o.refinements)));
  return adf_skeleton(m, basis, o);
}

/// Bones ending at a tip, each matched to the protrusion whose direction its tip lies along.
std::set<int> tips_reached(const Skeleton& s, const synth::Tentacles& t, const Mesh& posed, const Eigen::Vector3d& centre) {
  std::set<int> reached;
  for (const SkeletonBone& b : s.bones) {
    if (b.tip_vertex < 0) continue;
    const Eigen::Vector3d d = (posed.positions.row(b.tip_vertex).transpose() - centre).normalized();
    for (std::size_t i = 0; i < t.directions.size(); ++i) {
      const Eigen::Vector3d ref = (posed.positions.row(t.tips[i]).transpose() - centre).normalized();
      if (d.dot(ref) > 0.95) reached.insert(static_cast<int>(i));
    }
  }
  return reached;
}

/// Same partition of the vertices, whatever the segment numbers.
bool same_partition(const std::vector<std::int32_t>& a, const std::vector<std::int32_t>& b) {
  if (a.size() != b.size()) return false;
  std::map<std::int32_t, std::int32_t> ab, ba;
  for (std::size_t v = 0; v < a.size(); ++v) {
    const auto forward = ab.emplace(a[v], b[v]).first, backward = ba.emplace(b[v], a[v]).first;
    if (forward->second != b[v] || backward->second != a[v]) return false;
  }
  return true;
}

/// Every segment is connected on the mesh.
bool segments_connected(const Mesh& m, const Skeleton& s) {
  std::vector<std::vector<std::int32_t>> nb(static_cast<std::size_t>(m.num_vertices()));
  for (Eigen::Index f = 0; f < m.num_faces(); ++f) {
    for (int k = 0; k < 3; ++k) nb[static_cast<std::size_t>(m.triangles(f, k))].push_back(m.triangles(f, (k + 1) % 3));
    for (int k = 0; k < 3; ++k) nb[static_cast<std::size_t>(m.triangles(f, (k + 1) % 3))].push_back(m.triangles(f, k));
  }
  std::vector<bool> seen(nb.size(), false);
  std::set<std::int32_t> started;
  for (std::size_t v0 = 0; v0 < nb.size(); ++v0) {
    if (seen[v0]) continue;
    if (!started.insert(s.vertex_segment[v0]).second) return false;  // a second piece of a segment
    std::vector<std::size_t> stack = {v0};
    seen[v0] = true;
    while (!stack.empty()) {
      const std::size_t u = stack.back();
      stack.pop_back();
      for (std::int32_t w : nb[u]) {
        const auto wi = static_cast<std::size_t>(w);
        if (!seen[wi] && s.vertex_segment[wi] == s.vertex_segment[u]) seen[wi] = true, stack.push_back(wi);
      }
    }
  }
  return true;
}

}  // namespace

TEST_CASE("skeleton: a sphere is one joint and one segment") {
  const Mesh sphere = synth::icosphere(3);
  auto s = skeleton_of(sphere, {.t = 0.5, .refinements = 0});
  REQUIRE(s.ok());
  CHECK(s->bones.empty());
  CHECK(s->joints.size() == 1);
  CHECK(s->segments == 1);
}

TEST_CASE("skeleton: tentacles with k tips give k bones ending at the tips and k + 1 segments, at every refinement") {
  const std::vector<std::vector<double>> shapes = {{0.8, 1.2, 1.6}, {0.6, 1.0, 1.4, 1.8}, {0.7, 0.9, 1.2, 1.5, 1.9}};
  for (const auto& lengths : shapes) {
    const int k = static_cast<int>(lengths.size());
    const auto t = synth::tentacles(lengths, 4, 7);
    for (int refinements : {0, 1, 2}) {
      CAPTURE(k);
      CAPTURE(refinements);
      auto s = skeleton_of(t.mesh, {.t = 0.5, .refinements = refinements});
      REQUIRE(s.ok());
      int tip_bones = 0;
      for (const auto& b : s->bones) {
        tip_bones += b.tip_vertex >= 0;
        REQUIRE(b.points.size() >= 2);
        if (b.tip_vertex >= 0) CHECK((b.points.back() - t.mesh.positions.row(b.tip_vertex).transpose()).norm() == 0.0);
      }
      CHECK(tip_bones == k);
      CHECK(tips_reached(*s, t, t.mesh, Eigen::Vector3d::Zero()).size() == static_cast<std::size_t>(k));
      CHECK(s->segments == k + 1);
      CHECK(segments_connected(t.mesh, *s));
      CHECK(s->levels >= 1);
      for (std::int32_t a : s->vertex_area) CHECK((a >= 0 ? a < static_cast<int>(s->joints.size()) : -1 - a < static_cast<int>(s->bones.size())));
    }
  }
}

TEST_CASE("skeleton: unchanged under rigid motion, scaling and 1 % vertex noise") {
  const auto t = synth::tentacles({0.6, 1.0, 1.4, 1.8}, 4, 3);
  const SkeletonOptions o{.t = 0.5, .refinements = 1};
  auto reference = skeleton_of(t.mesh, o);
  REQUIRE(reference.ok());
  for (std::uint64_t seed : {1, 2, 3}) {
    CAPTURE(seed);
    const auto sim = synth::random_similarity(seed, 10.0, 0.3, 3.0);
    const Mesh moved = synth::transform_mesh(t.mesh, sim);
    auto s = skeleton_of(moved, o);
    REQUIRE(s.ok());
    CHECK(s->bones.size() == reference->bones.size());
    CHECK(s->joints.size() == reference->joints.size());
    CHECK(same_partition(s->vertex_segment, reference->vertex_segment));
    // The skeleton moves with the shape.
    for (std::size_t j = 0; j < s->joints.size(); ++j) {
      CHECK((s->joints[j].center - sim.apply(reference->joints[j].center)).norm() < 1e-6 * sim.scale);
    }
    // Noise of 1 % of the protrusions' width: the same structure.
    const Mesh noisy = synth::add_vertex_noise(t.mesh, 0.01 * 0.25, seed);
    auto n = skeleton_of(noisy, o);
    REQUIRE(n.ok());
    int tip_bones = 0;
    for (const auto& b : n->bones) tip_bones += b.tip_vertex >= 0;
    CHECK(tip_bones == 4);
    CHECK(n->segments == 5);
  }
}

TEST_CASE("skeleton: bad input is refused with a message") {
  const Mesh sphere = synth::icosphere(2);
  auto basis = testing::adf_basis_of(sphere, 0.5);
  REQUIRE(basis.ok());
  CHECK(adf_skeleton(sphere, *basis, {.t = -1}).status().code() == ErrorCode::kInvalidArgument);
  CHECK(adf_skeleton(sphere, *basis, {.kappa = 0}).status().code() == ErrorCode::kInvalidArgument);
  CHECK(adf_skeleton(synth::icosphere(3), *basis).status().code() == ErrorCode::kInvalidArgument);
  auto g = reeb_graph(sphere, Eigen::VectorXd::LinSpaced(sphere.num_vertices(), 0, 1));
  REQUIRE(g.ok());
  CHECK_FALSE(reeb_joints_and_bones(sphere, Eigen::VectorXd::Zero(3), *g, 0.1).ok());
  CHECK_FALSE(reeb_joints_and_bones(sphere, Eigen::VectorXd::LinSpaced(sphere.num_vertices(), 0, 1), *g, -1).ok());
  CHECK(adf_mean_scale(*basis, 0.0, 1.0).status().code() == ErrorCode::kInvalidArgument);
  CHECK(adf_mean_scale(*basis, 0.5, 0.0).status().code() == ErrorCode::kInvalidArgument);
  CHECK(*adf_mean_scale(*basis, 0.5, 2.0) == doctest::Approx(*adf_mean_scale(*basis, 0.5, 1.0) / 2));
}
