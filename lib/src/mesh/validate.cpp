#include "turnstyle/mesh/validate.h"

#include <algorithm>
#include <numeric>
#include <cmath>
#include <string>

#include "face_classes.h"
#include "turnstyle/mesh/topology.h"

namespace turnstyle {

void ProblemCount::add(std::int64_t id) {
  ++count;
  if (examples.size() < kMaxExamples) examples.push_back(id);
}

bool MeshReport::clean() const {
  return nonfinite_vertices.count == 0 && out_of_range_faces.count == 0 &&
         degenerate_faces.count == 0 && duplicate_faces.count == 0 &&
         nonmanifold_edges.count == 0 && nonmanifold_vertices.count == 0 &&
         inconsistent_edges.count == 0 && isolated_vertices.count == 0;
}

std::vector<std::string> MeshReport::problems() const {
  std::vector<std::string> out;
  auto line = [&](const ProblemCount& p, const char* what, const char* kind) {
    if (p.count == 0) return;
    std::string s = std::to_string(p.count) + " " + what + " (e.g. " + kind;
    for (std::size_t i = 0; i < p.examples.size(); ++i) {
      s += (i ? ", " : " ") + std::to_string(p.examples[i]);
    }
    out.push_back(s + ")");
  };
  line(nonfinite_vertices, "vertices with non-finite coordinates", "vertex");
  line(out_of_range_faces, "faces with indices out of range", "face");
  line(degenerate_faces, "degenerate faces", "face");
  line(duplicate_faces, "duplicate faces", "face");
  line(nonmanifold_edges, "non-manifold edges", "at face");
  line(nonmanifold_vertices, "non-manifold vertices", "vertex");
  line(inconsistent_edges, "edges with inconsistent orientation", "at face");
  line(isolated_vertices, "isolated vertices", "vertex");
  return out;
}

namespace {

/// Vertex and face problems; returns the faces that take part in the topology (valid, zero
/// area or with a non-finite vertex: their indices are sound).
std::vector<std::uint8_t> check_faces(const Mesh& mesh, MeshReport& r) {
  using detail::FaceClass;
  const std::int64_t n = mesh.num_vertices(), m = mesh.num_faces();
  for (std::int64_t i = 0; i < n; ++i) {
    if (!mesh.positions.row(i).allFinite()) r.nonfinite_vertices.add(i);
  }
  const std::vector<FaceClass> classes = detail::classify_faces(mesh);
  std::vector<std::uint8_t> topo(static_cast<std::size_t>(m), 0);
  std::vector<std::uint8_t> referenced(static_cast<std::size_t>(n), 0);
  for (std::int64_t f = 0; f < m; ++f) {
    switch (classes[f]) {
      case FaceClass::kOutOfRange: r.out_of_range_faces.add(f); continue;
      case FaceClass::kRepeatedIndex:
      case FaceClass::kZeroArea: r.degenerate_faces.add(f); break;
      case FaceClass::kDuplicate: r.duplicate_faces.add(f); break;
      case FaceClass::kValid:
      case FaceClass::kNonFinite: break;
    }
    for (int k = 0; k < 3; ++k) referenced[mesh.triangles(f, k)] = 1;
    topo[f] = (classes[f] == FaceClass::kValid || classes[f] == FaceClass::kZeroArea || classes[f] == FaceClass::kNonFinite);
  }
  for (std::int64_t i = 0; i < n; ++i) {
    if (!referenced[i]) r.isolated_vertices.add(i);
  }
  const Eigen::VectorXd areas = face_areas(mesh);
  for (std::int64_t f = 0; f < m; ++f) {
    if (topo[f] && std::isfinite(areas(f))) r.surface_area += areas(f);
  }
  return topo;
}

/// Edges: boundary (1 face), manifold (2, orientation checked), non-manifold (> 2); returns
/// the non-manifold ones.
std::vector<std::uint8_t> check_edges(const EdgeIncidence& inc, MeshReport& r) {
  r.num_edges = inc.num_edges();
  std::vector<std::uint8_t> edge_nonmanifold(inc.edges.size(), 0);
  for (std::int64_t e = 0; e < inc.num_edges(); ++e) {
    const auto val = inc.valence(e);
    const auto o = inc.offsets[e];
    if (val == 1) {
      r.boundary_edges.add(inc.faces[o]);
    } else if (val == 2) {
      if (inc.forward[o] == inc.forward[o + 1]) r.inconsistent_edges.add(inc.faces[o]);
    } else {
      r.nonmanifold_edges.add(inc.faces[o]);
      edge_nonmanifold[e] = 1;
    }
  }
  return edge_nonmanifold;
}

/// Non-manifold vertices: corners (3f + k) joined across manifold edges; a vertex whose
/// corners fall in more than one group has several fans around it. Returns them.
std::vector<std::uint8_t> check_vertex_fans(const Mesh& mesh, const EdgeIncidence& inc, const std::vector<std::uint8_t>& topo,
                                            MeshReport& r) {
  const std::int64_t n = mesh.num_vertices(), m = mesh.num_faces();
  UnionFind corners(static_cast<std::size_t>(3 * m));
  auto corner_of = [&](std::int32_t f, std::int32_t v) -> std::int64_t {
    for (int k = 0; k < 3; ++k) {
      if (mesh.triangles(f, k) == v) return 3 * static_cast<std::int64_t>(f) + k;
    }
    return -1;
  };
  for (std::int64_t e = 0; e < inc.num_edges(); ++e) {
    if (inc.valence(e) != 2) continue;
    const auto o = inc.offsets[e];
    const std::int32_t f0 = inc.faces[o], f1 = inc.faces[o + 1];
    for (std::int32_t v : inc.edges[e]) corners.unite(corner_of(f0, v), corner_of(f1, v));
  }
  std::vector<std::int64_t> fan_root(static_cast<std::size_t>(n), -1);
  std::vector<std::uint8_t> vertex_nonmanifold(static_cast<std::size_t>(n), 0);
  for (std::int64_t f = 0; f < m; ++f) {
    if (!topo[f]) continue;
    for (int k = 0; k < 3; ++k) {
      const std::int32_t v = mesh.triangles(f, k);
      const std::int64_t root = corners.find(3 * f + k);
      if (fan_root[v] < 0) {
        fan_root[v] = root;
      } else if (fan_root[v] != root && !vertex_nonmanifold[v]) {
        vertex_nonmanifold[v] = 1;
      }
    }
  }
  for (std::int64_t v = 0; v < n; ++v) {
    if (vertex_nonmanifold[v]) r.nonmanifold_vertices.add(v);
  }
  return vertex_nonmanifold;
}

/// Components and their topology: counts, boundary loops, orientability, Euler
/// characteristic and genus; largest (by faces) first.
std::vector<ComponentInfo> component_topology(const Mesh& mesh, const EdgeIncidence& inc, const std::vector<std::uint8_t>& topo,
                                              const std::vector<std::uint8_t>& edge_nonmanifold,
                                              const std::vector<std::uint8_t>& vertex_nonmanifold) {
  const std::int64_t n = mesh.num_vertices(), m = mesh.num_faces();
  const VertexComponents comps = vertex_components(n, mesh.triangles, topo);
  std::vector<ComponentInfo> info(static_cast<std::size_t>(comps.count));
  for (std::int64_t v = 0; v < n; ++v) {
    if (comps.component[v] < 0) continue;
    auto& c = info[comps.component[v]];
    ++c.vertices;
    if (vertex_nonmanifold[v]) c.manifold = false;
  }
  std::vector<std::int32_t> face_comp(static_cast<std::size_t>(m), -1);
  for (std::int64_t f = 0; f < m; ++f) {
    if (!topo[f]) continue;
    face_comp[f] = comps.component[mesh.triangles(f, 0)];
    ++info[face_comp[f]].faces;
  }
  // Boundary loops = cyclomatic number E_b − V_b + C_b of the boundary-edge graph per
  // component: independent of orientation, and a pinched (bow-tie) boundary counts twice.
  UnionFind boundary_uf(static_cast<std::size_t>(n));
  std::vector<std::uint8_t> on_boundary(static_cast<std::size_t>(n), 0);
  std::vector<std::int64_t> boundary_edges_per(info.size(), 0);
  for (std::int64_t e = 0; e < inc.num_edges(); ++e) {
    const auto& c = comps.component[inc.edges[e][0]];
    ++info[c].edges;
    if (edge_nonmanifold[e]) info[c].manifold = false;
    if (inc.valence(e) != 1) continue;
    ++boundary_edges_per[c];
    on_boundary[inc.edges[e][0]] = on_boundary[inc.edges[e][1]] = 1;
    boundary_uf.unite(inc.edges[e][0], inc.edges[e][1]);
  }
  std::vector<std::int64_t> boundary_vertices_per(info.size(), 0), boundary_parts_per(info.size(), 0);
  for (std::int64_t v = 0; v < n; ++v) {
    if (!on_boundary[v]) continue;
    ++boundary_vertices_per[comps.component[v]];
    if (boundary_uf.find(v) == v) ++boundary_parts_per[comps.component[v]];
  }
  // Orientability: a patch whose orientation walk met a contradiction (e.g. a Möbius strip)
  // makes its component non-orientable.
  const OrientationPatches patches = orientation_patches(inc, m, topo);
  for (std::int64_t f = 0; f < m; ++f) {
    if (topo[f] && !patches.orientable[patches.patch[f]]) info[face_comp[f]].orientable = false;
  }
  for (std::size_t c = 0; c < info.size(); ++c) {
    auto& ci = info[c];
    ci.boundary_loops = boundary_edges_per[c] - boundary_vertices_per[c] + boundary_parts_per[c];
    ci.euler_characteristic = ci.vertices - ci.edges + ci.faces;
    const std::int64_t twice_genus = 2 - ci.euler_characteristic - ci.boundary_loops;
    ci.genus = (ci.manifold && ci.orientable && twice_genus >= 0 && twice_genus % 2 == 0) ? twice_genus / 2 : -1;
  }
  std::stable_sort(info.begin(), info.end(), [](const ComponentInfo& a, const ComponentInfo& b) { return a.faces > b.faces; });
  return info;
}

}  // namespace

MeshReport validate_mesh(const Mesh& mesh) {
  MeshReport r;
  r.num_vertices = mesh.num_vertices();
  r.num_faces = mesh.num_faces();
  r.bounds = bounding_box(mesh);
  const std::vector<std::uint8_t> topo = check_faces(mesh, r);
  const EdgeIncidence inc = edge_incidence(mesh.triangles, topo);
  const std::vector<std::uint8_t> edge_nonmanifold = check_edges(inc, r);
  const std::vector<std::uint8_t> vertex_nonmanifold = check_vertex_fans(mesh, inc, topo, r);
  r.components = component_topology(mesh, inc, topo, edge_nonmanifold, vertex_nonmanifold);
  for (const ComponentInfo& c : r.components) {
    r.boundary_loops += c.boundary_loops;
    r.euler_characteristic += c.euler_characteristic;
  }
  return r;
}

}  // namespace turnstyle
