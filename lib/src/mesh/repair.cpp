#include "turnstyle/mesh/repair.h"

#include <algorithm>
#include <cmath>
#include <array>
#include <vector>

#include <Eigen/Geometry>

#include "face_classes.h"
#include "turnstyle/mesh/topology.h"

namespace turnstyle {
namespace {

/// Cell hash, in unsigned arithmetic: cell coordinates of a piece far from the origin (a board
/// square in millimetres, welded at 1e-9 of its size) reach 10¹¹, whose signed products would
/// overflow.
std::uint64_t cell_hash(const std::array<std::int64_t, 3>& c) {
  const auto u = [](std::int64_t x) { return static_cast<std::uint64_t>(x); };
  return (u(c[0]) * 73856093ULL ^ u(c[1]) * 19349663ULL ^ u(c[2]) * 83492791ULL) * 0x9e3779b97f4a7c15ULL;
}

/// Representative vertex for every vertex: the first earlier vertex within `tol` (exact
/// coordinate equality when tol == 0). Grid hashing with cell = tol, 27 neighbouring cells; the
/// grid is one open-addressing table of cells, each a chain of its vertices in index order.
std::vector<std::int32_t> weld_representatives(const Positions& p, double tol) {
  const std::int64_t n = p.rows();
  std::vector<std::int32_t> rep(static_cast<std::size_t>(n));
  const double cell = tol > 0.0 ? tol : 1.0;
  struct Cell {
    std::array<std::int64_t, 3> key;
    std::int32_t head = -1, tail = -1;  // first and last vertex of the chain; −1: empty slot
  };
  std::size_t slots = 16;
  while (slots < 2 * static_cast<std::size_t>(n)) slots *= 2;
  std::vector<Cell> table(slots);
  // One bit per slot, set once it holds a cell: a key whose first slot is empty is absent (the
  // table is probed linearly and never loses a cell), which the bits say without touching the
  // table, most of a vertex's 27 neighbour cells being empty.
  std::vector<std::uint64_t> occupied(slots / 64 + 1, 0);
  auto maybe_present = [&](const std::array<std::int64_t, 3>& key) {
    const std::size_t s = cell_hash(key) & (slots - 1);
    return (occupied[s >> 6] >> (s & 63) & 1) != 0;
  };
  std::vector<std::int32_t> next(static_cast<std::size_t>(n), -1);  // the chain's next vertex
  // The slot of `key`: its cell, or the empty slot where it would go.
  auto slot_of = [&](const std::array<std::int64_t, 3>& key) -> Cell& {
    for (std::size_t s = cell_hash(key) & (slots - 1);; s = (s + 1) & (slots - 1)) {
      if (table[s].head < 0 || table[s].key == key) return table[s];
    }
  };
  const int reach = tol > 0.0 ? 1 : 0;
  for (std::int64_t i = 0; i < n; ++i) {
    rep[i] = static_cast<std::int32_t>(i);
    const Eigen::Vector3d x = p.row(i);
    if (!x.allFinite()) continue;
    std::array<std::int64_t, 3> key;
    // Clamped before the conversion, which is undefined past the int64 range (a coordinate
    // 10¹⁸ cells from the origin shares its cell with farther ones: still compared exactly).
    for (int d = 0; d < 3; ++d) key[d] = static_cast<std::int64_t>(std::clamp(std::floor(x(d) / cell), -4e18, 4e18));
    bool found = false;
    for (int dx = -reach; dx <= reach && !found; ++dx) {
      for (int dy = -reach; dy <= reach && !found; ++dy) {
        for (int dz = -reach; dz <= reach && !found; ++dz) {
          const std::array<std::int64_t, 3> near{key[0] + dx, key[1] + dy, key[2] + dz};
          if (!maybe_present(near)) continue;
          const Cell& c = slot_of(near);
          for (std::int32_t j = c.head; j >= 0; j = next[static_cast<std::size_t>(j)]) {
            const bool close = tol > 0.0 ? (p.row(j) - p.row(i)).norm() <= tol
                                         : (p.row(j).array() == p.row(i).array()).all();
            if (close) {
              rep[i] = j;
              found = true;
              break;
            }
          }
        }
      }
    }
    if (found) continue;
    Cell& c = slot_of(key);
    if (c.head < 0) {
      c.key = key;
      c.head = static_cast<std::int32_t>(i);
      const auto s = static_cast<std::size_t>(&c - table.data());
      occupied[s >> 6] |= std::uint64_t{1} << (s & 63);
    } else {
      next[static_cast<std::size_t>(c.tail)] = static_cast<std::int32_t>(i);
    }
    c.tail = static_cast<std::int32_t>(i);
  }
  return rep;
}

Triangles select_faces(const Triangles& t, const std::vector<std::uint8_t>& keep) {
  std::int64_t count = 0;
  for (auto k : keep) count += k;
  Triangles out(count, 3);
  std::int64_t j = 0;
  for (std::int64_t f = 0; f < t.rows(); ++f) {
    if (keep[f]) out.row(j++) = t.row(f);
  }
  return out;
}

/// Step 1: drops faces with an index out of range or a non-finite vertex.
void drop_invalid_faces(Mesh& mesh, RepairReport& rep) {
  const auto classes = detail::classify_faces(mesh);
  std::vector<std::uint8_t> keep(classes.size(), 1);
  for (std::size_t f = 0; f < classes.size(); ++f) {
    if (classes[f] == detail::FaceClass::kOutOfRange || classes[f] == detail::FaceClass::kNonFinite) {
      keep[f] = 0;
      ++rep.invalid_faces_dropped;
    }
  }
  if (rep.invalid_faces_dropped) mesh.triangles = select_faces(mesh.triangles, keep);
}

/// Step 2: every face index replaced by its vertex's representative within `tolerance`;
/// returns the representatives.
std::vector<std::int32_t> weld_vertices(Mesh& mesh, double tolerance, RepairReport& rep) {
  std::vector<std::int32_t> representative = weld_representatives(mesh.positions, tolerance);
  for (std::int64_t i = 0; i < mesh.num_vertices(); ++i) rep.vertices_welded += representative[i] != i;
  for (std::int64_t f = 0; f < mesh.num_faces(); ++f) {
    for (int k = 0; k < 3; ++k) mesh.triangles(f, k) = representative[mesh.triangles(f, k)];
  }
  return representative;
}

/// Step 3: degenerate (repeated index, zero area) and duplicate faces, as the options ask.
void drop_degenerate_faces(Mesh& mesh, const RepairOptions& options, RepairReport& rep) {
  using detail::FaceClass;
  const auto classes = detail::classify_faces(mesh);
  std::vector<std::uint8_t> keep(classes.size(), 1);
  for (std::size_t f = 0; f < classes.size(); ++f) {
    const bool degenerate = classes[f] == FaceClass::kRepeatedIndex || classes[f] == FaceClass::kZeroArea;
    if (degenerate && options.drop_degenerate_faces) {
      keep[f] = 0;
      ++rep.degenerate_faces_dropped;
    } else if (classes[f] == FaceClass::kDuplicate && options.drop_duplicate_faces) {
      keep[f] = 0;
      ++rep.duplicate_faces_dropped;
    }
  }
  mesh.triangles = select_faces(mesh.triangles, keep);
}

/// Step 4: one orientation per orientable patch, flipping as few faces as possible; a closed
/// patch ends up facing outward (positive signed volume).
void orient_patches(Mesh& mesh, RepairReport& rep) {
  const std::int64_t m = mesh.num_faces();
  const OrientationPatches patches = orientation_patches(edge_incidence(mesh.triangles), m);
  const std::size_t count = patches.orientable.size();
  // Per patch: faces, faces to flip, and the signed volume once flipped.
  std::vector<std::int64_t> size(count, 0), flipped(count, 0);
  std::vector<double> volume(count, 0.0);
  for (std::int64_t f = 0; f < m; ++f) {
    const auto p = static_cast<std::size_t>(patches.patch[f]);
    ++size[p];
    flipped[p] += patches.flip[f];
    const Eigen::Vector3d a = mesh.positions.row(mesh.triangles(f, 0)), b = mesh.positions.row(mesh.triangles(f, 1)),
                          c = mesh.positions.row(mesh.triangles(f, 2));
    volume[p] += (patches.flip[f] ? -1.0 : 1.0) * a.dot(b.cross(c)) / 6.0;
  }
  std::vector<std::uint8_t> invert(count, 0);
  for (std::size_t p = 0; p < count; ++p) {
    if (!patches.orientable[p]) {
      ++rep.non_orientable_components;
      continue;
    }
    invert[p] = patches.closed[p] ? volume[p] < 0.0 : 2 * flipped[p] > size[p];
  }
  for (std::int64_t f = 0; f < m; ++f) {
    const auto p = static_cast<std::size_t>(patches.patch[f]);
    if (!patches.orientable[p]) continue;
    if ((patches.flip[f] != 0) != (invert[p] != 0)) {
      std::swap(mesh.triangles(f, 1), mesh.triangles(f, 2));
      ++rep.faces_flipped;
    }
  }
}

/// Which components step 5 keeps: the largest by face count, or all but the debris —
/// components under min_component_area of the largest one's area, or (drop_detached_components)
/// outside its bounding box grown by 5 % of its diagonal.
std::vector<std::uint8_t> components_to_keep(const Mesh& mesh, const VertexComponents& comps, const RepairOptions& options) {
  std::vector<std::int64_t> faces_per(static_cast<std::size_t>(comps.count), 0);
  std::vector<double> area_per(static_cast<std::size_t>(comps.count), 0.0);
  const Eigen::VectorXd areas = face_areas(mesh);
  for (std::int64_t f = 0; f < mesh.num_faces(); ++f) {
    const std::int32_t c = comps.component[mesh.triangles(f, 0)];
    ++faces_per[c];
    area_per[c] += areas(f);
  }
  std::vector<std::uint8_t> keep_component(static_cast<std::size_t>(comps.count), 0);
  if (options.keep_largest_component) {
    keep_component[std::max_element(faces_per.begin(), faces_per.end()) - faces_per.begin()] = 1;
    return keep_component;
  }
  const auto largest = static_cast<std::int32_t>(std::max_element(area_per.begin(), area_per.end()) - area_per.begin());
  std::vector<Eigen::AlignedBox3d> box(static_cast<std::size_t>(comps.count));
  for (std::int64_t v = 0; v < mesh.num_vertices(); ++v) {
    if (comps.component[v] >= 0) box[comps.component[v]].extend(mesh.positions.row(v).transpose());
  }
  Eigen::AlignedBox3d reach = box[largest];
  const double margin = 0.05 * reach.diagonal().norm();
  reach.extend(reach.min() - Eigen::Vector3d::Constant(margin)).extend(reach.max() + Eigen::Vector3d::Constant(margin));
  for (std::int32_t c = 0; c < comps.count; ++c) {
    const bool big = area_per[c] >= options.min_component_area * area_per[largest];
    const bool attached = !options.drop_detached_components || reach.intersects(box[c]);
    keep_component[c] = big && attached;
  }
  return keep_component;
}

/// Step 5: the faces of the components components_to_keep leaves out.
void drop_components(Mesh& mesh, const VertexComponents& comps, const RepairOptions& options, RepairReport& rep) {
  const std::vector<std::uint8_t> keep_component = components_to_keep(mesh, comps, options);
  std::vector<std::uint8_t> keep(static_cast<std::size_t>(mesh.num_faces()), 1);
  for (std::int64_t f = 0; f < mesh.num_faces(); ++f) {
    if (!keep_component[comps.component[mesh.triangles(f, 0)]]) {
      keep[f] = 0;
      ++rep.faces_in_dropped_components;
    }
  }
  rep.components_dropped = std::count(keep_component.begin(), keep_component.end(), 0);
  mesh.triangles = select_faces(mesh.triangles, keep);
}

/// Step 6: vertices no face uses, dropped; `vertex_map` (one entry per vertex) gets each
/// vertex's new index or −1.
void drop_unreferenced_vertices(Mesh& mesh, std::vector<std::int32_t>& vertex_map, RepairReport& rep) {
  const std::int64_t n = mesh.num_vertices();
  std::vector<std::uint8_t> used(static_cast<std::size_t>(n), 0);
  for (std::int64_t f = 0; f < mesh.num_faces(); ++f) {
    for (int k = 0; k < 3; ++k) used[mesh.triangles(f, k)] = 1;
  }
  std::int32_t next = 0;
  for (std::int64_t i = 0; i < n; ++i) vertex_map[i] = used[i] ? next++ : -1;
  rep.unreferenced_vertices_dropped = n - next;
  Positions kept(next, 3);
  for (std::int64_t i = 0; i < n; ++i) {
    if (vertex_map[i] >= 0) kept.row(vertex_map[i]) = mesh.positions.row(i);
  }
  mesh.positions = std::move(kept);
  for (std::int64_t f = 0; f < mesh.num_faces(); ++f) {
    for (int k = 0; k < 3; ++k) mesh.triangles(f, k) = vertex_map[mesh.triangles(f, k)];
  }
}

}  // namespace

std::vector<std::string> RepairReport::actions() const {
  std::vector<std::string> out;
  auto add = [&](std::int64_t n, const char* what) {
    if (n > 0) out.push_back(std::string(what) + " " + std::to_string(n));
  };
  add(invalid_faces_dropped, "dropped invalid faces (index out of range or non-finite vertex):");
  add(vertices_welded, "welded vertices:");
  add(degenerate_faces_dropped, "dropped degenerate faces:");
  add(duplicate_faces_dropped, "dropped duplicate faces:");
  add(faces_flipped, "flipped faces to a consistent orientation:");
  add(non_orientable_components, "left non-orientable components as they are:");
  add(components_dropped, "dropped components (all but the largest, or debris: small or detached):");
  add(unreferenced_vertices_dropped, "dropped unreferenced vertices:");
  return out;
}

Result<RepairedMesh> repair_mesh(const Mesh& input, const RepairOptions& options) {
  RepairedMesh out;
  Mesh mesh = input;
  RepairReport& rep = out.report;
  const std::int64_t n = mesh.num_vertices();
  if (options.drop_invalid_faces) {
    drop_invalid_faces(mesh, rep);
  } else {
    TS_RETURN_IF_ERROR(check_mesh(mesh, Limits{}).with_context("repair without dropping invalid faces"));
  }
  std::vector<std::int32_t> representative;
  if (options.weld_tolerance >= 0.0) representative = weld_vertices(mesh, options.weld_tolerance, rep);
  // Welding can create degenerate and duplicate faces.
  if (options.drop_degenerate_faces || options.drop_duplicate_faces) drop_degenerate_faces(mesh, options, rep);
  if (mesh.num_faces() == 0) {
    return Status(ErrorCode::kDegenerateInput, "repair left no faces: every face was invalid or degenerate");
  }
  const VertexComponents comps = vertex_components(n, mesh.triangles);
  if (options.orient_consistently) orient_patches(mesh, rep);
  if ((options.keep_largest_component || options.min_component_area > 0 || options.drop_detached_components) && comps.count > 1) {
    drop_components(mesh, comps, options, rep);
  }
  out.vertex_map.resize(static_cast<std::size_t>(n));
  if (options.drop_unreferenced_vertices) {
    drop_unreferenced_vertices(mesh, out.vertex_map, rep);
  } else {
    for (std::int64_t i = 0; i < n; ++i) out.vertex_map[i] = static_cast<std::int32_t>(i);
  }
  // Welded vertices map to their representative's new index.
  if (!representative.empty()) {
    for (std::int64_t i = 0; i < n; ++i) {
      if (representative[i] != i) out.vertex_map[i] = out.vertex_map[representative[i]];
    }
  }
  out.mesh = std::move(mesh);
  return out;
}

}  // namespace turnstyle
