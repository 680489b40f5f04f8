// The verdict on a scan's features (pipeline/verdict.h): what preparing did, what the outline
// and descriptor stages could not resolve.
#include <doctest/doctest.h>

#include <algorithm>
#include <string>

#include "turnstyle/pipeline/processor.h"
#include "turnstyle/pipeline/verdict.h"
#include "turnstyle/synth/synthetic.h"

using namespace turnstyle;

namespace {

ProcessResult processed(const Mesh& mesh, bool descriptors = false) {
  FeatureOptions o;
  o.descriptors = descriptors;
  o.descriptor_base_points = 200;
  auto r = Processor(o).process(mesh);
  REQUIRE(r.ok());
  return std::move(*r);
}

bool has_note(const FeatureVerdict& v, const std::string& text) {
  return std::any_of(v.notes.begin(), v.notes.end(), [&](const std::string& n) { return n.find(text) != std::string::npos; });
}

std::vector<synth::ProfilePoint> rook() { return synth::chess_profile(synth::ChessPiece::kRook, synth::random_chess_style(5)); }

}  // namespace

TEST_CASE("a clean piece: trusted, nothing to say") {
  const ProcessResult r = processed(synth::revolution_surface(rook(), 64, 200), true);
  CHECK(r.verdict.trusted());
  CHECK(r.verdict.notes.empty());
}

TEST_CASE("a flat-shaded piece: welded, and trusted") {
  const Mesh clean = synth::revolution_surface(rook(), 32, 60);
  const ProcessResult r = processed(synth::faceted(clean));
  CHECK(r.verdict.trusted());
  CHECK(has_note(r.verdict, "welded by position: " + std::to_string(clean.num_faces()) + " components as it came, 1 once welded"));
}

TEST_CASE("a hollow shell: the inner wall lies inside the outline, which stays trusted") {
  const Mesh outer = synth::revolution_surface(rook(), 48, 120);
  const Mesh hollow = synth::with_inner_wall(outer, 0.7);
  const ProcessResult r = processed(hollow);
  CHECK(r.verdict.outline_trusted);
  CHECK(has_note(r.verdict, "of the surface lies inside the outline, unseen by it"));
  // The inner wall is 0.7 of the outer's radius: ~41 % of the area, all but its ends inside
  // (measured 30 %); of the solid rook only its well lies inside (measured 5 %).
  auto o = outline(hollow);
  REQUIRE(o.ok());
  const double share = area_inside_outline(hollow, *o, 0.015);
  CHECK(share > 0.25);
  CHECK(share < 0.42);
  CHECK(area_inside_outline(outer, *o, 0.015) < 0.1);
  // A ball set on a neck hides only its underside: no note.
  auto style = synth::random_chess_style(5);
  style.separate_head = true;
  const ProcessResult pawn = processed(synth::scanned_chess_piece(synth::ChessPiece::kPawn, style, 3, 0));
  CHECK_FALSE(has_note(pawn.verdict, "inside the outline"));
}

TEST_CASE("a box is not a solid of revolution: its outline is doubtful") {
  const ProcessResult r = processed(synth::box(Eigen::Vector3d(1.0, 2.0, 3.0), 8));
  CHECK_FALSE(r.verdict.outline_trusted);
  CHECK(has_note(r.verdict, "low rotational symmetry"));
}

TEST_CASE("a coarse mesh does not resolve the smallest radius: its descriptors are doubtful") {
  const Mesh coarse = synth::revolution_surface(rook(), 10, 16);
  REQUIRE(coarse.num_faces() < 300);
  const ProcessResult r = processed(coarse, true);
  CHECK(r.verdict.outline_trusted);
  CHECK_FALSE(r.verdict.descriptors_trusted);
  CHECK(has_note(r.verdict, "radius 0.04 of the bounding sphere"));
  REQUIRE(r.features.descriptors.has_value());
  CHECK(r.features.descriptors->unresolved_share[1] > 0.5);
  CHECK(r.features.descriptors->unresolved_share[3] == 0.0);
}

TEST_CASE("verdict inputs it cannot use give no finding") {
  Outline empty;
  CHECK(area_inside_outline(Mesh{}, empty, 0.015) == 0.0);
  const Mesh mesh = synth::with_inner_wall(synth::revolution_surface(rook(), 24, 40), 0.7);
  CHECK(area_inside_outline(mesh, empty, 0.015) == 0.0);  // no curve, no height
  auto o = outline(mesh);
  REQUIRE(o.ok());
  CHECK(area_inside_outline(mesh, *o, 0.015) > 0.2);
  Mesh out_of_range = mesh;
  out_of_range.triangles(3, 1) = static_cast<std::int32_t>(mesh.num_vertices());
  CHECK(area_inside_outline(out_of_range, *o, 0.015) == 0.0);  // refused, not read past the end
  Outline nan_curve = *o;
  nan_curve.curve(5, 0) = NAN;
  CHECK(area_inside_outline(mesh, nan_curve, 0.015) == 0.0);
  // A raw mesh with an index out of range: its valid faces' components are counted.
  Mesh broken = synth::faceted(synth::revolution_surface(rook(), 16, 20));
  broken.triangles(0, 0) = static_cast<std::int32_t>(broken.num_vertices() + 5);
  const FeatureVerdict v = feature_verdict(broken, synth::revolution_surface(rook(), 16, 20), nullptr, nullptr);
  CHECK(has_note(v, "components as it came, 1 once welded"));
}
