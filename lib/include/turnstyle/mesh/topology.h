// Combinatorial structure of a triangle list: undirected edges with their incident faces,
// union–find, and vertex components. Shared by validation, repair and later the Reeb graph.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "turnstyle/mesh/mesh.h"

namespace turnstyle {

/// Disjoint sets over 0 … n−1 with path halving and union by size.
class UnionFind {
 public:
  explicit UnionFind(std::size_t n);
  std::int64_t find(std::int64_t x);
  /// Returns true when x and y were in different sets.
  bool unite(std::int64_t x, std::int64_t y);
  std::size_t size() const { return parent_.size(); }

 private:
  std::vector<std::int64_t> parent_;
  std::vector<std::int64_t> rank_size_;
};

/// Undirected edges of the faces selected by `face_mask` (all when empty). Edge e joins
/// vertices edges[e][0] < edges[e][1]; its incident faces are
/// faces[offsets[e] … offsets[e+1]), with forward[j] = 1 when that face traverses the edge
/// from edges[e][0] to edges[e][1]. face_edges[3f + k] is the edge opposite corner k of f
/// (−1 for a face not selected). Faces must have indices in range (a face with a negative
/// index is left out, as if not selected).
struct EdgeIncidence {
  std::vector<std::array<std::int32_t, 2>> edges;
  std::vector<std::int64_t> offsets;
  std::vector<std::int32_t> faces;
  std::vector<std::uint8_t> forward;
  std::vector<std::int32_t> face_edges;

  std::int64_t num_edges() const { return static_cast<std::int64_t>(edges.size()); }
  std::int64_t valence(std::int64_t e) const { return offsets[e + 1] - offsets[e]; }
};

EdgeIncidence edge_incidence(const Triangles& triangles,
                             const std::vector<std::uint8_t>& face_mask = {});

/// Faces joined through manifold (two-face) edges form patches; each patch is oriented by a
/// breadth-first walk from its first face. flip[f] = 1 when face f must be reversed to agree
/// with that face (−1 for faces not selected), patch[f] its patch id; per patch, `orientable`
/// is false when the walk met a contradiction (a Möbius strip) and `closed` is false when the
/// patch has a boundary or non-manifold edge.
struct OrientationPatches {
  std::vector<std::int8_t> flip;
  std::vector<std::int32_t> patch;
  std::vector<std::uint8_t> orientable, closed;
};
OrientationPatches orientation_patches(const EdgeIncidence& incidence, std::int64_t num_faces,
                                       const std::vector<std::uint8_t>& face_mask = {});

/// Component id per vertex (vertices joined through the selected faces), numbered 0 …
/// count−1 in order of first vertex; unreferenced vertices get −1.
struct VertexComponents {
  std::vector<std::int32_t> component;
  std::int32_t count = 0;
};
VertexComponents vertex_components(std::int64_t num_vertices, const Triangles& triangles,
                                   const std::vector<std::uint8_t>& face_mask = {});

}  // namespace turnstyle
