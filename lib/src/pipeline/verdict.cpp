#include "turnstyle/pipeline/verdict.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "turnstyle/mesh/topology.h"

namespace turnstyle {
namespace {

/// Bins of the outline's radius envelope along the height.
constexpr int kEnvelopeBins = 1024;

/// The bin of x ∈ [0, 1] among `bins`, clamped (in floating point, before the conversion).
int bin_of(double x, int bins) { return static_cast<int>(std::clamp(std::floor(x * bins), 0.0, bins - 1.0)); }

/// The outline's largest radius at each of kEnvelopeBins heights (unit height), over every
/// segment whose height range meets the bin: the outer radius, overhangs included.
std::vector<double> radius_envelope(const Curve& curve) {
  std::vector<double> env(kEnvelopeBins, 0.0);
  for (Eigen::Index i = 0; i + 1 < curve.rows(); ++i) {
    const double h0 = curve(i, 1), h1 = curve(i + 1, 1), r0 = curve(i, 0), r1 = curve(i + 1, 0);
    const int b0 = bin_of(std::min(h0, h1), kEnvelopeBins), b1 = bin_of(std::max(h0, h1), kEnvelopeBins);
    for (int b = b0; b <= b1; ++b) env[static_cast<std::size_t>(b)] = std::max({env[static_cast<std::size_t>(b)], r0, r1});
  }
  return env;
}

std::string percent(double share) {
  char text[16];
  std::snprintf(text, sizeof text, "%.0f %%", 100 * share);
  return text;
}

/// Components of the faces whose indices are in range (a raw mesh may hold others).
std::int32_t component_count(const Mesh& mesh) {
  std::vector<std::uint8_t> valid(static_cast<std::size_t>(mesh.num_faces()), 1);
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const auto v = mesh.triangles(f, k);
      if (v < 0 || v >= mesh.num_vertices()) valid[static_cast<std::size_t>(f)] = 0;
    }
  }
  return vertex_components(mesh.num_vertices(), mesh.triangles, valid).count;
}

}  // namespace

double area_inside_outline(const Mesh& mesh, const Outline& outline, double tolerance) {
  const double height = outline.axis.height;
  const Curve& c = outline.curve;
  if (mesh.num_faces() == 0 || c.rows() < 2 || !(height > 0) || !check_mesh(mesh).ok() || !c.allFinite()) return 0.0;
  const std::vector<double> env = radius_envelope(c);
  // The segments within `tolerance` of each height bin: a point can be that close only to them.
  constexpr int kSegmentBins = 256;
  std::vector<std::vector<Eigen::Index>> near(kSegmentBins);
  auto segment_bin = [](double h) { return bin_of(h, kSegmentBins); };
  for (Eigen::Index i = 0; i + 1 < c.rows(); ++i) {
    const int b0 = segment_bin(std::min(c(i, 1), c(i + 1, 1)) - tolerance), b1 = segment_bin(std::max(c(i, 1), c(i + 1, 1)) + tolerance);
    for (int b = b0; b <= b1; ++b) near[static_cast<std::size_t>(b)].push_back(i);
  }
  const Eigen::Vector3d d = outline.axis.direction.normalized();
  const Eigen::VectorXd areas = face_areas(mesh);
  double inside = 0, total = 0;
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    const Eigen::Vector3d p = (mesh.positions.row(mesh.triangles(f, 0)) + mesh.positions.row(mesh.triangles(f, 1)) +
                               mesh.positions.row(mesh.triangles(f, 2))).transpose() / 3.0;
    const Eigen::Vector3d q = p - outline.axis.point;
    const Eigen::RowVector2d x(((q - q.dot(d) * d).norm()) / height, q.dot(d) / height);  // (radius, height)
    total += areas(f);
    const int b = bin_of(x(1), kEnvelopeBins);
    if (!(x(0) < env[static_cast<std::size_t>(b)] - tolerance)) continue;  // on or outside the outline
    double nearest = INFINITY;
    for (const Eigen::Index i : near[static_cast<std::size_t>(segment_bin(x(1)))]) {
      const Eigen::RowVector2d a = c.row(i), e = c.row(i + 1) - c.row(i);
      const double t = e.squaredNorm() > 0 ? std::clamp((x - a).dot(e) / e.squaredNorm(), 0.0, 1.0) : 0.0;
      nearest = std::min(nearest, (x - (a + t * e)).norm());
      if (nearest <= tolerance) break;
    }
    if (nearest > tolerance) inside += areas(f);
  }
  return total > 0 ? inside / total : 0.0;
}

VerdictMeasures verdict_measures(const Mesh& raw, const Mesh& prepared, const Outline* outline, const VerdictOptions& options) {
  VerdictMeasures m;
  m.components_as_it_came = component_count(raw);
  m.components_welded = component_count(prepared);
  if (outline != nullptr) m.inner_area_share = area_inside_outline(prepared, *outline, options.outline_tolerance);
  return m;
}

FeatureVerdict feature_verdict(const Mesh& raw, const Mesh& prepared, const Outline* outline, const DescriptorSet* descriptors,
                               const VerdictOptions& options) {
  return feature_verdict(verdict_measures(raw, prepared, outline, options), outline, descriptors, options);
}

FeatureVerdict feature_verdict(const VerdictMeasures& measures, const Outline* outline, const DescriptorSet* descriptors,
                               const VerdictOptions& options) {
  FeatureVerdict v;
  const std::int32_t before = measures.components_as_it_came, after = measures.components_welded;
  if (before > after) {
    v.notes.push_back("welded by position: " + std::to_string(before) + " components as it came, " + std::to_string(after) + " once welded");
  }
  if (outline != nullptr) {
    const double score = outline->axis.symmetry_score;
    if (!(score >= options.min_symmetry)) {
      v.outline_trusted = false;
      char text[128];
      std::snprintf(text, sizeof text, "low rotational symmetry (score %.2f): the outline stands for a solid of revolution this piece is not",
                    score);
      v.notes.emplace_back(text);
    }
    const double inner = measures.inner_area_share;
    if (inner > options.inner_area_share) {
      v.notes.push_back(percent(inner) + " of the surface lies inside the outline, unseen by it (an inner wall, a cavity, a hidden part)");
    }
  }
  if (descriptors != nullptr) {
    for (std::size_t ri = 1; ri < kDescriptorRadii.size(); ++ri) {
      const double share = descriptors->unresolved_share[ri];
      if (!(share > options.max_unresolved_share)) continue;
      if (ri == 1) v.descriptors_trusted = false;
      char text[160];
      std::snprintf(text, sizeof text, "radius %.2f of the bounding sphere: %s of its balls hold under %d vertices and were measured on larger ones",
                    kDescriptorRadii[ri], percent(share).c_str(), kMinPatchVertices);
      v.notes.emplace_back(text);
    }
  }
  return v;
}

}  // namespace turnstyle
