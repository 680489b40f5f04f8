// validate_mesh: the report `turnstyle info` prints — counts, topology and every problem
// class a scanner mesh can have, each with a count and a few example elements.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "turnstyle/mesh/mesh.h"

namespace turnstyle {

/// How many elements show one problem, and the first few of them (vertex or face ids).
struct ProblemCount {
  std::int64_t count = 0;
  std::vector<std::int64_t> examples;  ///< at most ProblemCount::kMaxExamples ids
  static constexpr std::size_t kMaxExamples = 5;
  void add(std::int64_t id);
};

/// One connected component (vertices joined through faces).
struct ComponentInfo {
  std::int64_t vertices = 0;
  std::int64_t faces = 0;
  std::int64_t edges = 0;
  std::int64_t boundary_loops = 0;
  std::int64_t euler_characteristic = 0;  ///< V - E + F
  bool manifold = true;                   ///< no non-manifold edge or vertex
  bool orientable = true;                 ///< a consistent orientation exists
  /// (2 - χ - b) / 2 for a manifold orientable component, -1 otherwise.
  std::int64_t genus = -1;
};

struct MeshReport {
  std::int64_t num_vertices = 0;
  std::int64_t num_faces = 0;
  std::int64_t num_edges = 0;  ///< undirected edges of the valid faces
  BoundingBox bounds;
  double surface_area = 0.0;

  ProblemCount nonfinite_vertices;     ///< NaN or Inf coordinate
  ProblemCount out_of_range_faces;     ///< an index < 0 or >= #V
  ProblemCount degenerate_faces;       ///< repeated index or (relative) zero area
  ProblemCount duplicate_faces;        ///< same vertex set as an earlier face
  ProblemCount nonmanifold_edges;      ///< edge with more than two faces (first face id given)
  ProblemCount nonmanifold_vertices;   ///< faces around the vertex form several fans
  ProblemCount inconsistent_edges;     ///< two faces traverse the edge in the same direction
  ProblemCount isolated_vertices;      ///< referenced by no face
  ProblemCount boundary_edges;         ///< edge with exactly one face

  std::int64_t boundary_loops = 0;
  std::int64_t euler_characteristic = 0;
  std::vector<ComponentInfo> components;  ///< largest first

  /// True when there is no problem at all (boundaries are not problems).
  bool clean() const;
  /// One line per problem found, e.g. "3 degenerate faces (e.g. 4, 9, 17)".
  std::vector<std::string> problems() const;
};

/// Degenerate-face rule: |e1 × e2| <= kDegenerateRelativeArea · (longest edge)², i.e. the
/// triangle's height is below 1e-12 of its longest edge (or two indices coincide).
inline constexpr double kDegenerateRelativeArea = 1e-12;

/// Full report on `mesh`. Never fails: a broken mesh is what the report is for.
/// Faces with out-of-range indices are counted and then left out of every other check.
MeshReport validate_mesh(const Mesh& mesh);

}  // namespace turnstyle
