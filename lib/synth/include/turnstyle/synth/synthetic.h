// Synthetic meshes with known answers, shared by tests, benchmarks and `turnstyle synth`.
// Every generator is deterministic: the same arguments (and seed) give the same mesh.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "turnstyle/mesh/mesh.h"
#include "turnstyle/shape/features.h"

namespace turnstyle::synth {

/// Icosahedron subdivided `level` times (4^level × 20 faces), projected to the sphere.
Mesh icosphere(int level, double radius = 1.0);

/// Torus of revolution about z: major radius R, minor r, nu × nv quads split in two.
Mesh uv_torus(double major_radius, double minor_radius, int nu, int nv);

/// Closed orientable surface of genus `genus` (0 … 8): a rounded slab with `genus` holes in a
/// row, extracted from its signed distance by marching tetrahedra and smoothed onto the
/// isosurface. `cell` is the grid spacing (slab thickness 0.5, hole pitch 1).
Mesh genus_surface(int genus, double cell = 0.05);

/// A profile point in the (radius, height) half-plane.
struct ProfilePoint {
  double radius;
  double height;
};

/// Surface of revolution about z of a profile polyline from bottom to top, resampled to
/// `profile_samples` points by arc length (0 keeps the given points). An end with radius 0
/// becomes a pole; an end with radius > 0 is capped by a flat disc when `capped`.
Mesh revolution_surface(const std::vector<ProfilePoint>& profile, int angular_samples,
                        int profile_samples = 0, bool capped = true);

/// Capped cylinder about z of radius r and height h, from z = 0 to z = h.
Mesh cylinder(double radius, double height, int angular_samples, int height_samples);

/// Capsule about z: a cylinder of radius r and length h with hemispherical ends.
Mesh capsule(double radius, double height, int angular_samples, int height_samples);

/// Axis-aligned box [0, sx] × [0, sy] × [0, sz], each face an n × n grid (closed, genus 0).
Mesh box(const Eigen::Vector3d& size, int subdivisions);

/// A closed tube of radius r bent along a circular arc of radius R through `angle` radians
/// (in the xy-plane), with flat caps: clearly not rotationally symmetric about any axis.
Mesh bent_tube(double tube_radius, double bend_radius, double angle, int along, int around);

/// Flat a × b rectangle in the z = 0 plane, [0,a]×[0,b], nx × ny quads, with boundary.
Mesh rectangle(double a, double b, int nx, int ny);

/// A "tentacles" body: a unit sphere (icosphere of `level`) pushed out radially along k
/// directions into smooth protrusions of the given lengths. Tip i is the vertex of largest
/// radius along directions()[i].
struct Tentacles {
  Mesh mesh;
  std::vector<Eigen::Vector3d> directions;  ///< unit, one per protrusion
  std::vector<std::int32_t> tips;           ///< vertex at the end of each protrusion
};
Tentacles tentacles(const std::vector<double>& lengths, int level = 5, std::uint64_t seed = 1,
                    double width = 0.25);

/// A closed, bumpy, sphere-like surface of about `vertices` vertices (marching tetrahedra on a
/// sphere perturbed by six random plane waves): generic, so no eigenvalue is multiple. For
/// benchmarks and solver tests at a chosen size.
Mesh bumpy_sphere(std::int64_t vertices, std::uint64_t seed = 1);

/// Adds independent Gaussian noise of standard deviation `sigma` to every coordinate.
Mesh add_vertex_noise(const Mesh& mesh, double sigma, std::uint64_t seed);

/// A similarity transform x ↦ s·R·x + t.
struct Similarity {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  double scale = 1.0;
  Eigen::Vector3d apply(const Eigen::Vector3d& x) const { return scale * (rotation * x) + translation; }
};

/// A random rotation (uniform on SO(3)), translation in [-t, t]³ and scale in [s_lo, s_hi].
Similarity random_similarity(std::uint64_t seed, double max_translation = 10.0,
                             double min_scale = 0.5, double max_scale = 2.0);

/// Applies `transform` to every vertex.
Mesh transform_mesh(const Mesh& mesh, const Similarity& transform);

/// A flat-shaded export of `mesh`: every face with three vertices of its own, at the same
/// positions (as many components as faces until the vertices are welded).
Mesh faceted(const Mesh& mesh);

/// A hollow shell, as 3D-printing models come: `mesh` and an inner wall, the same surface with
/// its distance to the z axis scaled by `inner` (0 < inner < 1) and its faces reversed, a
/// component of its own.
Mesh with_inner_wall(const Mesh& mesh, double inner);

/// The five rotationally symmetric chess functions (thesis §7.5.1; the knight is excluded there).
enum class ChessPiece { kPawn, kRook, kBishop, kQueen, kKing };
inline constexpr int kChessPieces = 5;
const char* chess_piece_name(ChessPiece piece);  ///< "pawn", "rook", ...

/// Style of one chess set: what every piece of the set shares. Function sets the height and
/// the head (ball, tower, mitre, crown, crown with a finial); style sets the base, stem, collar
/// and proportions, a fainter signal than function as in the thesis. An outlier set (the
/// thesis's "babushka" set 024) has a bulbous body instead of base, stem and collar.
struct ChessStyle {
  double base_radius = 0.48, base_height = 0.12;
  bool stepped_base = false;       ///< a second, narrower plinth step
  double stem_bottom = 0.24, stem_taper = 0.7;  ///< stem radius at the bottom, top/bottom ratio
  double collar = 1.4;             ///< collar radius relative to the stem top
  double collar_thickness = 0.04;
  double proportion = 1.0;         ///< height scale
  double head_scale = 1.0;
  /// Per function (ChessPiece order): the set's own height and head size relative to the
  /// common table. Real sets are not one table times a scale: relative to their pawns, the
  /// kings of Debian's BrutalChess, DreamChess and glass sets stand 1.62, 1.99 and 1.82 tall,
  /// their rooks 1.10, 1.12 and 1.27.
  std::array<double, 5> height_ratio = {1.0, 1.0, 1.0, 1.0, 1.0};
  std::array<double, 5> head_ratio = {1.0, 1.0, 1.0, 1.0, 1.0};
  bool outlier = false;
  /// The pawn's ball is a separate closed part set onto a neck, as CAD sets model it (Debian's
  /// BrutalChess: 18 % of the pawn's area): a scan pipeline must keep both parts.
  bool separate_head = false;
};
/// A random style (one-part pieces); `outlier` forces the bulbous outlier kind.
ChessStyle random_chess_style(std::uint64_t seed, bool outlier = false);
/// Profile (radius, height) of a piece from the bottom axis point to the top axis point.
std::vector<ProfilePoint> chess_profile(ChessPiece piece, const ChessStyle& style);

/// A "scanned" piece: the style's parameters varied by up to ±5 % for this piece, the surface
/// of revolution at a random angular (48–96) and profile (160–320) resolution (two parts for the
/// pawn of a `separate_head` style), vertex noise of 0.15 % of the height, `holes` small holes
/// punched out, then a random rigid motion and scale.
Mesh scanned_chess_piece(ChessPiece piece, const ChessStyle& style, std::uint64_t seed, int holes = 2);

/// The ten tooth types of the thesis's dataset (§7.5.2), upper case = upper jaw: 7M, 6M
/// (upper molars), 6m (lower molar), 5P, 4P (upper premolars), 4p (lower premolar), 3C (upper
/// canine), 1I (upper incisor), 1i, 2i (lower incisors).
enum class ToothType { k7M, k6M, k6m, k5P, k4P, k4p, k3C, k1I, k1i, k2i };
inline constexpr int kToothTypes = 10;
const char* tooth_type_name(ToothType type);  ///< "7M", "6M", ...

/// What the teeth of one mouth share: cusp sharpness, proportions, cusp height, surface
/// roughness and wear. Its effect is consistent across tooth types, as the consistency
/// learning of §7.3 assumes.
struct MouthStyle {
  double cusp_sharpness = 1.0;  ///< > 1: narrower cusps
  double width = 1.0, depth = 1.0, height = 1.0;  ///< proportions
  double cusp_height = 1.0;
  double roughness = 0.004;     ///< amplitude of the surface ripple, crown units
  double wear = 0.1;            ///< fraction of the cusp relief worn flat
  std::uint64_t texture_seed = 1;
  /// How far the mirror side's crowns are from mirror copies of the first side's: each cusp's
  /// height and width by up to this fraction, its position by up to a quarter of it (crown
  /// units), the wear by up to twice it, and their surface ripple drawn anew (0: the first
  /// side's crowns mirrored, ripple and all). Real left and right crowns of one mouth are alike,
  /// not equal.
  double side_variation = 0.08;
};
MouthStyle random_mouth_style(std::uint64_t seed);

/// A tooth crown: an ellipsoid of type-specific proportions with the type's occlusal relief
/// (molars 4 or 5 cusps, premolars 2, the canine 1, incisors an incisal edge), shaped by the
/// mouth's style. `mirror` gives the other side of the mouth: x negated, and the crown varied
/// by the style's side_variation (seeded by the style and type, so deterministic). `resolution`
/// selects the tessellation: 0 an icosphere (level 4), 1 a latitude–longitude sphere (the
/// "differently meshed" duplicates of §7.5.2). Posed at the origin, crown up (+z).
Mesh tooth_crown(ToothType type, const MouthStyle& style, bool mirror, int resolution = 0);

/// Features of a labelled shape made without a mesh — what a library of 10⁵ shapes is built
/// from in a benchmark or a test, where meshing and describing each would take hours. Each
/// part (outline profile, descriptor histograms, ShapeDNA, as `options` asks) is a profile set
/// by the function, changed by the style in the same way for every function (as §7.3 assumes),
/// plus noise per shape; the second descriptor sampling differs from the first by noise. Not
/// the features of any real shape. `scan` changes the noise alone: another scan of the same
/// shape.
ShapeFeatures synthetic_shape_features(int style, int function, const FeatureOptions& options, std::uint64_t seed, std::uint64_t scan = 0);

}  // namespace turnstyle::synth
