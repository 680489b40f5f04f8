#include "turnstyle/mesh/topology.h"

#include <algorithm>
#include <numeric>
#include <queue>

namespace turnstyle {

UnionFind::UnionFind(std::size_t n) : parent_(n), rank_size_(n, 1) {
  std::iota(parent_.begin(), parent_.end(), std::int64_t{0});
}

std::int64_t UnionFind::find(std::int64_t x) {
  while (parent_[x] != x) {
    parent_[x] = parent_[parent_[x]];
    x = parent_[x];
  }
  return x;
}

bool UnionFind::unite(std::int64_t x, std::int64_t y) {
  x = find(x);
  y = find(y);
  if (x == y) return false;
  if (rank_size_[x] < rank_size_[y]) std::swap(x, y);
  parent_[y] = x;
  rank_size_[x] += rank_size_[y];
  return true;
}

EdgeIncidence edge_incidence(const Triangles& triangles, const std::vector<std::uint8_t>& face_mask) {
  const std::int64_t m = triangles.rows();
  struct HalfEdge {
    std::int32_t lo, hi, face;
    std::uint8_t corner, forward;
  };
  // Ordered by (lo, hi, face, corner): a counting sort by lo, then each vertex's few
  // half-edges by insertion.
  // A face with a negative index (out of range: the caller's error) is left out, as if masked.
  const auto selected = [&](std::int64_t f) {
    return (face_mask.empty() || face_mask[f]) && triangles(f, 0) >= 0 && triangles(f, 1) >= 0 && triangles(f, 2) >= 0;
  };
  const auto half_edge = [&](std::int64_t f, int k) {
    const std::int32_t a = triangles(f, (k + 1) % 3), b = triangles(f, (k + 2) % 3);
    return HalfEdge{std::min(a, b), std::max(a, b), static_cast<std::int32_t>(f), static_cast<std::uint8_t>(k), static_cast<std::uint8_t>(a < b)};
  };
  const auto before = [](const HalfEdge& x, const HalfEdge& y) {
    if (x.hi != y.hi) return x.hi < y.hi;
    if (x.face != y.face) return x.face < y.face;
    return x.corner < y.corner;
  };
  std::int64_t vertices = 0;
  for (std::int64_t f = 0; f < m; ++f) {
    if (!selected(f)) continue;
    for (int k = 0; k < 3; ++k) vertices = std::max<std::int64_t>(vertices, std::int64_t{triangles(f, k)} + 1);
  }
  std::vector<HalfEdge> half;
  if (vertices > 12 * m + 64) {
    // Indices far beyond what the faces can use (the caller's error): a comparison sort, so
    // that memory stays in proportion to the faces.
    for (std::int64_t f = 0; f < m; ++f) {
      if (!selected(f)) continue;
      for (int k = 0; k < 3; ++k) half.push_back(half_edge(f, k));
    }
    std::sort(half.begin(), half.end(), [&](const HalfEdge& x, const HalfEdge& y) { return x.lo != y.lo ? x.lo < y.lo : before(x, y); });
  } else {
    std::vector<std::int64_t> start(static_cast<std::size_t>(vertices) + 1, 0);
    for (std::int64_t f = 0; f < m; ++f) {
      if (!selected(f)) continue;
      for (int k = 0; k < 3; ++k) ++start[static_cast<std::size_t>(half_edge(f, k).lo) + 1];
    }
    for (std::size_t v = 0; v + 1 < start.size(); ++v) start[v + 1] += start[v];
    half.resize(static_cast<std::size_t>(start.back()));
    std::vector<std::int64_t> fill(start.begin(), start.end() - 1);
    for (std::int64_t f = 0; f < m; ++f) {
      if (!selected(f)) continue;
      for (int k = 0; k < 3; ++k) {
        const HalfEdge h = half_edge(f, k);
        half[static_cast<std::size_t>(fill[static_cast<std::size_t>(h.lo)]++)] = h;
      }
    }
    for (std::size_t v = 0; v + 1 < start.size(); ++v) {
      const auto first = half.begin() + start[v], last = half.begin() + start[v + 1];
      if (last - first > 32) {
        std::sort(first, last, before);
        continue;
      }
      for (auto i = first; i != last; ++i) {
        for (auto j = i; j != first && before(*j, *(j - 1)); --j) std::iter_swap(j, j - 1);
      }
    }
  }

  EdgeIncidence out;
  out.face_edges.assign(static_cast<std::size_t>(3 * m), -1);
  out.faces.reserve(half.size());
  out.forward.reserve(half.size());
  out.offsets.push_back(0);
  for (std::size_t i = 0; i < half.size(); ++i) {
    if (i == 0 || half[i].lo != half[i - 1].lo || half[i].hi != half[i - 1].hi) {
      if (i != 0) out.offsets.push_back(static_cast<std::int64_t>(i));
      out.edges.push_back({half[i].lo, half[i].hi});
    }
    const auto e = static_cast<std::int32_t>(out.edges.size() - 1);
    out.faces.push_back(half[i].face);
    out.forward.push_back(half[i].forward);
    out.face_edges[3 * static_cast<std::size_t>(half[i].face) + half[i].corner] = e;
  }
  out.offsets.push_back(static_cast<std::int64_t>(half.size()));
  if (half.empty()) out.offsets.assign(1, 0);
  return out;
}

OrientationPatches orientation_patches(const EdgeIncidence& inc, std::int64_t num_faces,
                                       const std::vector<std::uint8_t>& face_mask) {
  OrientationPatches out;
  out.flip.assign(static_cast<std::size_t>(num_faces), -1);
  out.patch.assign(static_cast<std::size_t>(num_faces), -1);
  std::queue<std::int32_t> queue;
  for (std::int64_t seed = 0; seed < num_faces; ++seed) {
    if ((!face_mask.empty() && !face_mask[seed]) || out.flip[seed] >= 0) continue;
    const auto id = static_cast<std::int32_t>(out.orientable.size());
    out.orientable.push_back(1);
    out.closed.push_back(1);
    out.flip[seed] = 0;
    out.patch[seed] = id;
    queue.push(static_cast<std::int32_t>(seed));
    while (!queue.empty()) {
      const std::int32_t f = queue.front();
      queue.pop();
      for (int k = 0; k < 3; ++k) {
        const std::int32_t e = inc.face_edges[3 * static_cast<std::size_t>(f) + k];
        if (inc.valence(e) != 2) {
          out.closed[id] = 0;
          continue;
        }
        const auto o = inc.offsets[e];
        const std::int32_t g = inc.faces[o] == f ? inc.faces[o + 1] : inc.faces[o];
        // Consistent neighbours traverse their shared edge in opposite directions.
        const auto want = static_cast<std::int8_t>(out.flip[f] ^ (inc.forward[o] == inc.forward[o + 1] ? 1 : 0));
        if (out.flip[g] < 0) {
          out.flip[g] = want;
          out.patch[g] = id;
          queue.push(g);
        } else if (out.flip[g] != want) {
          out.orientable[id] = 0;
        }
      }
    }
  }
  return out;
}

VertexComponents vertex_components(std::int64_t num_vertices, const Triangles& triangles,
                                   const std::vector<std::uint8_t>& face_mask) {
  UnionFind uf(static_cast<std::size_t>(num_vertices));
  std::vector<std::uint8_t> used(static_cast<std::size_t>(num_vertices), 0);
  for (Eigen::Index f = 0; f < triangles.rows(); ++f) {
    if (!face_mask.empty() && !face_mask[f]) continue;
    uf.unite(triangles(f, 0), triangles(f, 1));
    uf.unite(triangles(f, 0), triangles(f, 2));
    used[triangles(f, 0)] = used[triangles(f, 1)] = used[triangles(f, 2)] = 1;
  }
  VertexComponents out;
  out.component.assign(static_cast<std::size_t>(num_vertices), -1);
  std::vector<std::int32_t> label_of_root(static_cast<std::size_t>(num_vertices), -1);
  for (std::int64_t v = 0; v < num_vertices; ++v) {
    if (!used[v]) continue;
    const auto r = uf.find(v);
    if (label_of_root[r] < 0) label_of_root[r] = out.count++;
    out.component[v] = label_of_root[r];
  }
  return out;
}

}  // namespace turnstyle
