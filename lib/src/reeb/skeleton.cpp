#include "turnstyle/reeb/skeleton.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <set>

#include "turnstyle/spectral/diffusion.h"

// Choices where §5.5 is terse, written down:
// - "Neighbouring joint areas are glued together": joints whose areas share a mesh edge are one
//   joint; a bone left without vertices joins its two ends.
// - Sink edges (§5.5.3) are absorbed into the joint of their start: an edge is one when no
//   other edge leaves its start node and every edge arriving there is one (or none arrives),
//   so the trunk from each minimum up to the first split is a joint.
// - A bone of the finer graph is grafted (§5.5.4) when every vertex of it lies in one
//   improvement joint of the coarser structure; the rest of that joint is split into its
//   connected components, and every bone that touched it is reconnected to the component it
//   touches (at its low end for its start, its high end for its end). A grafted bone between
//   two joints hangs from the largest component (the coarse joint's remainder: the hierarchy
//   of §5.5.4, not the finer ADF's values, says which end is the parent); one that would
//   join a component to itself is not grafted (it would add a loop the surface lacks).
// - The one-parent-many-children joint centre is the centroid of the joint's vertices in the
//   parent bone's Reeb edge; bone polylines are the centroids of `bone_samples` value bins of
//   the bone's vertices between the two joint centres (or the tip vertex).

namespace turnstyle {
namespace {

struct UnionFind {
  std::vector<std::int32_t> parent;
  explicit UnionFind(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  std::int32_t find(std::int32_t x) {
    while (parent[static_cast<std::size_t>(x)] != x) x = parent[static_cast<std::size_t>(x)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(x)])];
    return x;
  }
  void unite(std::int32_t a, std::int32_t b) {
    a = find(a), b = find(b);
    if (a != b) parent[static_cast<std::size_t>(std::max(a, b))] = std::min(a, b);
  }
};

/// Vertex neighbours (CSR) from the triangles.
struct Adjacency {
  std::vector<std::int64_t> offsets;
  std::vector<std::int32_t> neighbours;
  explicit Adjacency(const Mesh& mesh) {
    const auto n = static_cast<std::size_t>(mesh.num_vertices());
    std::vector<std::vector<std::int32_t>> lists(n);
    for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
      for (int k = 0; k < 3; ++k) {
        const std::int32_t a = mesh.triangles(f, k), b = mesh.triangles(f, (k + 1) % 3);
        lists[static_cast<std::size_t>(a)].push_back(b);
        lists[static_cast<std::size_t>(b)].push_back(a);
      }
    }
    offsets.assign(n + 1, 0);
    for (std::size_t v = 0; v < n; ++v) {
      std::sort(lists[v].begin(), lists[v].end());
      lists[v].erase(std::unique(lists[v].begin(), lists[v].end()), lists[v].end());
      offsets[v + 1] = offsets[v] + static_cast<std::int64_t>(lists[v].size());
      neighbours.insert(neighbours.end(), lists[v].begin(), lists[v].end());
    }
  }
  template <class F>
  void for_each(std::int32_t v, F&& f) const {
    for (auto i = offsets[static_cast<std::size_t>(v)]; i < offsets[static_cast<std::size_t>(v) + 1]; ++i) f(neighbours[static_cast<std::size_t>(i)]);
  }
};

struct Bone {
  std::int32_t start = -1, end = -1, tip = -1;
  std::int32_t reeb_edge = -1;
  int level = 0;
};

/// One structure of joints and bones over the mesh's vertices.
struct Structure {
  std::vector<std::int32_t> area;  // joint id ≥ 0, or −1 − bone id
  std::vector<bool> improvement;   // per joint
  std::vector<Bone> bones;
  int joints() const { return static_cast<int>(improvement.size()); }
};

constexpr std::int32_t bone_area(std::size_t b) { return -1 - static_cast<std::int32_t>(b); }
constexpr std::size_t bone_of(std::int32_t area) { return static_cast<std::size_t>(-1 - area); }

/// §5.5.3 on one Reeb graph.
Structure decompose(const Eigen::VectorXd& f, const ReebGraph& g, double eps, int level) {
  const std::size_t E = g.edges.size(), N = g.nodes.size();
  std::vector<std::vector<std::int32_t>> leaving(N), arriving(N);
  for (std::size_t e = 0; e < E; ++e) {
    leaving[static_cast<std::size_t>(g.edges[e].start)].push_back(static_cast<std::int32_t>(e));
    arriving[static_cast<std::size_t>(g.edges[e].end)].push_back(static_cast<std::int32_t>(e));
  }
  auto value = [&](std::int32_t node) { return g.nodes[static_cast<std::size_t>(node)].value; };
  auto is_sink = [&](std::int32_t node) { return g.nodes[static_cast<std::size_t>(node)].type == VertexType::kSink; };
  // Sink edges, bottom up (edges sorted by their start value).
  std::vector<std::int32_t> order(E);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::int32_t a, std::int32_t b) {
    return value(g.edges[static_cast<std::size_t>(a)].start) < value(g.edges[static_cast<std::size_t>(b)].start);
  });
  std::vector<bool> sink_edge(E, false), absorbed(E, false);
  for (std::int32_t e : order) {
    const std::int32_t s = g.edges[static_cast<std::size_t>(e)].start;
    if (leaving[static_cast<std::size_t>(s)].size() != 1) continue;
    bool parents_sink = true;
    for (std::int32_t p : arriving[static_cast<std::size_t>(s)]) parents_sink = parents_sink && sink_edge[static_cast<std::size_t>(p)];
    sink_edge[static_cast<std::size_t>(e)] = parents_sink;
  }
  UnionFind nodes(N);
  for (std::size_t e = 0; e < E; ++e) {
    const ReebEdge& edge = g.edges[e];
    const double span = value(edge.end) - value(edge.start);
    absorbed[e] = sink_edge[e] || span < (is_sink(edge.end) ? 3 : 2) * eps;
    if (absorbed[e]) nodes.unite(edge.start, edge.end);
  }
  // A node is a tip when it is a maximum reached only by a bone.
  std::vector<bool> tip(N, false);
  for (std::size_t n = 0; n < N; ++n) {
    tip[n] = is_sink(static_cast<std::int32_t>(n)) && nodes.find(static_cast<std::int32_t>(n)) == static_cast<std::int32_t>(n) &&
             std::none_of(arriving[n].begin(), arriving[n].end(), [&](std::int32_t e) { return absorbed[static_cast<std::size_t>(e)]; }) &&
             std::none_of(leaving[n].begin(), leaving[n].end(), [&](std::int32_t e) { return absorbed[static_cast<std::size_t>(e)]; });
  }
  // Joints: the union-find roots of non-tip nodes.
  std::map<std::int32_t, std::int32_t> joint_of_root;
  Structure s;
  auto joint = [&](std::int32_t node) {
    const std::int32_t r = nodes.find(node);
    auto [it, fresh] = joint_of_root.emplace(r, static_cast<std::int32_t>(s.improvement.size()));
    if (fresh) s.improvement.push_back(false);
    return it->second;
  };
  std::vector<std::int32_t> edge_bone(E, -1);
  for (std::size_t e = 0; e < E; ++e) {
    if (absorbed[e]) continue;
    const ReebEdge& edge = g.edges[e];
    Bone b;
    b.start = joint(edge.start);
    b.end = tip[static_cast<std::size_t>(edge.end)] ? -1 : joint(edge.end);
    b.tip = b.end < 0 ? g.nodes[static_cast<std::size_t>(edge.end)].vertex : -1;
    b.reeb_edge = static_cast<std::int32_t>(e);
    b.level = level;
    edge_bone[e] = static_cast<std::int32_t>(s.bones.size());
    s.bones.push_back(b);
  }
  for (std::size_t n = 0; n < N; ++n) {
    if (!tip[n] && is_sink(static_cast<std::int32_t>(n))) s.improvement[static_cast<std::size_t>(joint(static_cast<std::int32_t>(n)))] = true;
  }
  s.area.assign(static_cast<std::size_t>(f.size()), 0);
  for (Eigen::Index v = 0; v < f.size(); ++v) {
    const auto e = static_cast<std::size_t>(g.vertex_edge[static_cast<std::size_t>(v)]);
    const ReebEdge& edge = g.edges[e];
    std::int32_t a;
    if (absorbed[e]) {
      a = joint(edge.start);
    } else if (f[v] <= value(edge.start) + eps) {
      a = joint(edge.start);
    } else if (!tip[static_cast<std::size_t>(edge.end)] && f[v] >= value(edge.end) - eps) {
      a = joint(edge.end);
    } else {
      a = bone_area(static_cast<std::size_t>(edge_bone[e]));
    }
    s.area[static_cast<std::size_t>(v)] = a;
  }
  return s;
}

/// Renumbers joints and bones after unions / removals: joints by `joint_root`, bones kept where
/// `keep_bone`.
Structure renumber(const Structure& s, UnionFind& joints, const std::vector<bool>& keep_bone) {
  Structure out;
  std::vector<std::int32_t> new_joint(static_cast<std::size_t>(s.joints()), -1), new_bone(s.bones.size(), -1);
  for (int j = 0; j < s.joints(); ++j) {
    const std::int32_t r = joints.find(j);
    if (new_joint[static_cast<std::size_t>(r)] < 0) {
      new_joint[static_cast<std::size_t>(r)] = out.joints();
      out.improvement.push_back(false);
    }
    new_joint[static_cast<std::size_t>(j)] = new_joint[static_cast<std::size_t>(r)];
    if (s.improvement[static_cast<std::size_t>(j)]) out.improvement[static_cast<std::size_t>(new_joint[static_cast<std::size_t>(j)])] = true;
  }
  for (std::size_t b = 0; b < s.bones.size(); ++b) {
    if (!keep_bone[b]) continue;
    Bone nb = s.bones[b];
    nb.start = new_joint[static_cast<std::size_t>(nb.start)];
    if (nb.end >= 0) nb.end = new_joint[static_cast<std::size_t>(nb.end)];
    new_bone[b] = static_cast<std::int32_t>(out.bones.size());
    out.bones.push_back(nb);
  }
  out.area.resize(s.area.size());
  for (std::size_t v = 0; v < s.area.size(); ++v) {
    const std::int32_t a = s.area[v];
    if (a >= 0) {
      out.area[v] = new_joint[static_cast<std::size_t>(a)];
    } else if (new_bone[bone_of(a)] >= 0) {
      out.area[v] = bone_area(static_cast<std::size_t>(new_bone[bone_of(a)]));
    } else {
      out.area[v] = new_joint[static_cast<std::size_t>(s.bones[bone_of(a)].start)];  // an emptied bone's stray vertex
    }
  }
  return out;
}

/// Removes joints left without vertices and bones (absorbed slivers), renumbering the rest.
Structure drop_empty_joints(const Structure& s) {
  std::vector<bool> used(static_cast<std::size_t>(s.joints()), false);
  for (std::int32_t a : s.area) {
    if (a >= 0) used[static_cast<std::size_t>(a)] = true;
  }
  for (const Bone& b : s.bones) {
    used[static_cast<std::size_t>(b.start)] = true;
    if (b.end >= 0) used[static_cast<std::size_t>(b.end)] = true;
  }
  std::vector<std::int32_t> id(used.size(), -1);
  Structure out;
  for (std::size_t j = 0; j < used.size(); ++j) {
    if (!used[j]) continue;
    id[j] = out.joints();
    out.improvement.push_back(s.improvement[j]);
  }
  out.bones = s.bones;
  for (Bone& b : out.bones) {
    b.start = id[static_cast<std::size_t>(b.start)];
    if (b.end >= 0) b.end = id[static_cast<std::size_t>(b.end)];
  }
  out.area = s.area;
  for (std::int32_t& a : out.area) {
    if (a >= 0) a = id[static_cast<std::size_t>(a)];
  }
  return out;
}

/// Glues joints whose areas touch and drops bones without vertices (joining their ends).
Structure glue(const Structure& s, const Adjacency& adj) {
  UnionFind joints(static_cast<std::size_t>(s.joints()));
  std::vector<std::int64_t> bone_vertices(s.bones.size(), 0);
  for (std::size_t v = 0; v < s.area.size(); ++v) {
    const std::int32_t a = s.area[v];
    if (a < 0) {
      ++bone_vertices[bone_of(a)];
      continue;
    }
    adj.for_each(static_cast<std::int32_t>(v), [&](std::int32_t w) {
      if (s.area[static_cast<std::size_t>(w)] >= 0) joints.unite(a, s.area[static_cast<std::size_t>(w)]);
    });
  }
  std::vector<bool> keep(s.bones.size(), true);
  for (std::size_t b = 0; b < s.bones.size(); ++b) {
    if (bone_vertices[b] > 0) continue;
    keep[b] = false;
    if (s.bones[b].end >= 0) joints.unite(s.bones[b].start, s.bones[b].end);
  }
  return renumber(s, joints, keep);
}

/// Connected components of the vertices of joint `j` (−1 elsewhere), numbered from `first`.
int split_joint(Structure& s, std::int32_t j, const Adjacency& adj, std::vector<std::int32_t>& component, std::int32_t first) {
  int count = 0;
  std::vector<std::int32_t> stack;
  for (std::size_t v = 0; v < s.area.size(); ++v) {
    if (s.area[v] != j || component[v] >= 0) continue;
    const std::int32_t c = count == 0 ? j : first + count - 1;
    ++count;
    stack.push_back(static_cast<std::int32_t>(v));
    component[v] = c;
    while (!stack.empty()) {
      const std::int32_t u = stack.back();
      stack.pop_back();
      adj.for_each(u, [&](std::int32_t w) {
        if (s.area[static_cast<std::size_t>(w)] == j && component[static_cast<std::size_t>(w)] < 0) {
          component[static_cast<std::size_t>(w)] = c;
          stack.push_back(w);
        }
      });
    }
  }
  return count;
}

/// §5.5.4: grafts the fine structure's bones that lie inside one improvement joint of `coarse`.
/// Returns how many were grafted.
int graft(Structure& coarse, const Structure& fine, const Eigen::VectorXd& f_fine, const ReebGraph& g_fine, const Adjacency& adj) {
  const std::size_t V = coarse.area.size();
  std::vector<std::vector<std::int32_t>> fine_bone_vertices(fine.bones.size());
  for (std::size_t v = 0; v < V; ++v) {
    if (fine.area[v] < 0) fine_bone_vertices[bone_of(fine.area[v])].push_back(static_cast<std::int32_t>(v));
  }
  std::set<std::int32_t> touched;
  int grafted = 0;
  const std::size_t first_new = coarse.bones.size();
  for (std::size_t b = 0; b < fine.bones.size(); ++b) {
    const auto& verts = fine_bone_vertices[b];
    if (verts.empty()) continue;
    const std::int32_t j = coarse.area[static_cast<std::size_t>(verts.front())];
    if (j < 0 || !coarse.improvement[static_cast<std::size_t>(j)]) continue;
    if (!std::all_of(verts.begin(), verts.end(), [&](std::int32_t v) { return coarse.area[static_cast<std::size_t>(v)] == j; })) continue;
    Bone nb = fine.bones[b];
    nb.start = j;  // reconnected below
    nb.end = nb.end >= 0 ? j : -1;
    const std::size_t id = coarse.bones.size();
    coarse.bones.push_back(nb);
    for (std::int32_t v : verts) coarse.area[static_cast<std::size_t>(v)] = bone_area(id);
    touched.insert(j);
    ++grafted;
  }
  // Split what is left of each touched joint and reconnect the bones that touched it.
  std::vector<std::int32_t> component(V, -1);
  for (std::int32_t j : touched) {
    const std::int32_t first = coarse.joints();
    const int parts = split_joint(coarse, j, adj, component, first);
    for (int p = 1; p < parts; ++p) coarse.improvement.push_back(false);
    for (std::size_t v = 0; v < V; ++v) {
      if (coarse.area[v] == j) coarse.area[v] = component[v];
    }
    std::vector<std::int32_t> parts_ids = {j};
    for (int p = 1; p < parts; ++p) parts_ids.push_back(first + p - 1);
    std::map<std::int32_t, std::int64_t> part_size;
    for (std::size_t v = 0; v < V; ++v) {
      if (std::find(parts_ids.begin(), parts_ids.end(), coarse.area[v]) != parts_ids.end()) ++part_size[coarse.area[v]];
    }
    // Slivers left between the grafted bones and the old ones are not joints: a part of fewer
    // than max(4, V/500) vertices joins the area it borders most (smallest parts first).
    const std::int64_t min_part = std::max<std::int64_t>(4, static_cast<std::int64_t>(V) / 500);
    std::vector<std::int32_t> by_size = parts_ids;
    std::sort(by_size.begin(), by_size.end(), [&](std::int32_t a, std::int32_t b) { return part_size[a] < part_size[b]; });
    for (std::int32_t part : by_size) {
      if (part_size[part] >= min_part || by_size.size() < 2) continue;
      std::map<std::int32_t, std::int64_t> border;
      for (std::size_t v = 0; v < V; ++v) {
        if (coarse.area[v] != part) continue;
        adj.for_each(static_cast<std::int32_t>(v), [&](std::int32_t w) {
          if (coarse.area[static_cast<std::size_t>(w)] != part) ++border[coarse.area[static_cast<std::size_t>(w)]];
        });
      }
      if (border.empty()) continue;
      const std::int32_t into = std::max_element(border.begin(), border.end(), [](auto& x, auto& y) { return x.second < y.second; })->first;
      for (std::int32_t& a : coarse.area) {
        if (a == part) a = into;
      }
      if (into >= 0) part_size[into] += part_size[part];
      part_size[part] = 0;
    }
    parts_ids.erase(std::remove_if(parts_ids.begin(), parts_ids.end(), [&](std::int32_t p) { return part_size[p] == 0; }), parts_ids.end());
    // Improvement: a part still holding a maximum of the finer ADF.
    for (std::int32_t part : parts_ids) coarse.improvement[static_cast<std::size_t>(part)] = false;
    for (const ReebNode& n : g_fine.nodes) {
      if (n.type != VertexType::kSink) continue;
      const std::int32_t a = coarse.area[static_cast<std::size_t>(n.vertex)];
      if (std::find(parts_ids.begin(), parts_ids.end(), a) != parts_ids.end()) coarse.improvement[static_cast<std::size_t>(a)] = true;
    }
    // Each bone ending at j: the part it touches at that end (mean value of the contact).
    for (std::size_t b = 0; b < coarse.bones.size(); ++b) {
      Bone& bone = coarse.bones[b];
      if (bone.start != j && bone.end != j) continue;
      std::map<std::int32_t, std::pair<double, int>> contact;  // part → (sum of values, count)
      for (std::size_t v = 0; v < V; ++v) {
        if (coarse.area[v] != bone_area(b)) continue;
        adj.for_each(static_cast<std::int32_t>(v), [&](std::int32_t w) {
          const std::int32_t a = coarse.area[static_cast<std::size_t>(w)];
          if (std::find(parts_ids.begin(), parts_ids.end(), a) == parts_ids.end()) return;
          contact[a].first += f_fine[w];
          contact[a].second += 1;
        });
      }
      if (contact.empty()) continue;
      auto mean = [](const std::pair<double, int>& c) { return c.first / c.second; };
      auto low = std::min_element(contact.begin(), contact.end(), [&](auto& x, auto& y) { return mean(x.second) < mean(y.second); });
      auto high = std::max_element(contact.begin(), contact.end(), [&](auto& x, auto& y) { return mean(x.second) < mean(y.second); });
      if (b >= first_new && bone.end >= 0) {
        // A grafted bone hangs from the largest part (what remains of the coarse joint, nearer
        // the coarse skeleton's root) and leads to another.
        std::int32_t root = contact.begin()->first, other = -1;
        for (const auto& [part, c] : contact) {
          if (part_size[part] > part_size[root]) root = part;
        }
        for (const auto& [part, c] : contact) {
          if (part != root && (other < 0 || part_size[part] > part_size[other])) other = part;
        }
        bone.start = root;
        bone.end = other >= 0 ? other : root;
        continue;
      }
      if (bone.start == j) bone.start = low->first;
      if (bone.end == j) bone.end = high->first;
    }
  }
  // A grafted bone between two joints that still connects one part to itself would add a loop
  // the surface does not have: it goes back into that part.
  std::vector<bool> keep(coarse.bones.size(), true);
  for (std::size_t b = first_new; b < coarse.bones.size(); ++b) {
    const Bone& bone = coarse.bones[b];
    if (bone.end < 0 || bone.end != bone.start) continue;
    keep[b] = false;
    --grafted;
    for (std::int32_t& a : coarse.area) {
      if (a == bone_area(b)) a = bone.start;
    }
  }
  UnionFind same(static_cast<std::size_t>(coarse.joints()));
  coarse = drop_empty_joints(renumber(coarse, same, keep));
  return grafted;
}

/// Centres, polylines, parent/child lists and the segmentation of §5.5.5.
Skeleton finish(const Mesh& mesh, const Structure& s, const std::vector<Eigen::VectorXd>& level_f,
                const std::vector<ReebGraph>& level_graph, int bone_samples) {
  const std::size_t V = s.area.size();
  Eigen::VectorXd w = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(V));  // barycentric vertex areas
  const Eigen::VectorXd fa = face_areas(mesh);
  for (Eigen::Index t = 0; t < mesh.num_faces(); ++t) {
    for (int k = 0; k < 3; ++k) w[mesh.triangles(t, k)] += fa[t] / 3;
  }
  Skeleton out;
  out.joints.resize(static_cast<std::size_t>(s.joints()));
  out.bones.resize(s.bones.size());
  out.vertex_area = s.area;
  std::vector<Eigen::Vector3d> joint_sum(out.joints.size(), Eigen::Vector3d::Zero());
  std::vector<double> joint_weight(out.joints.size(), 0);
  for (std::size_t v = 0; v < V; ++v) {
    const std::int32_t a = s.area[v];
    const Eigen::Vector3d p = mesh.positions.row(static_cast<Eigen::Index>(v)).transpose();
    if (a >= 0) {
      joint_sum[static_cast<std::size_t>(a)] += w[static_cast<Eigen::Index>(v)] * p;
      joint_weight[static_cast<std::size_t>(a)] += w[static_cast<Eigen::Index>(v)];
      ++out.joints[static_cast<std::size_t>(a)].vertices;
    } else {
      ++out.bones[bone_of(a)].vertices;
    }
  }
  for (std::size_t b = 0; b < s.bones.size(); ++b) {
    const Bone& bone = s.bones[b];
    out.bones[b].start_joint = bone.start;
    out.bones[b].end_joint = bone.end;
    out.bones[b].tip_vertex = bone.tip;
    out.bones[b].level = bone.level;
    out.joints[static_cast<std::size_t>(bone.start)].child_bones.push_back(static_cast<std::int32_t>(b));
    if (bone.end >= 0) out.joints[static_cast<std::size_t>(bone.end)].parent_bones.push_back(static_cast<std::int32_t>(b));
  }
  for (std::size_t j = 0; j < out.joints.size(); ++j) {
    SkeletonJoint& joint = out.joints[j];
    joint.improvement = s.improvement[j];
    joint.center = joint_weight[j] > 0 ? Eigen::Vector3d(joint_sum[j] / joint_weight[j]) : Eigen::Vector3d::Zero();
    if (joint.parent_bones.size() == 1 && joint.child_bones.size() >= 2) {
      // One parent, many children: the centre moves to the joint's part of the parent's Reeb edge.
      const Bone& parent = s.bones[static_cast<std::size_t>(joint.parent_bones[0])];
      const ReebGraph& g = level_graph[static_cast<std::size_t>(parent.level)];
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      double weight = 0;
      for (std::size_t v = 0; v < V; ++v) {
        if (s.area[v] != static_cast<std::int32_t>(j) || g.vertex_edge[v] != parent.reeb_edge) continue;
        sum += w[static_cast<Eigen::Index>(v)] * mesh.positions.row(static_cast<Eigen::Index>(v)).transpose();
        weight += w[static_cast<Eigen::Index>(v)];
      }
      if (weight > 0) joint.center = sum / weight;
    }
  }
  // Bone polylines: value-binned centroids of the bone's vertices between its ends.
  std::vector<std::vector<std::int32_t>> bone_vertices(s.bones.size());
  for (std::size_t v = 0; v < V; ++v) {
    if (s.area[v] < 0) bone_vertices[bone_of(s.area[v])].push_back(static_cast<std::int32_t>(v));
  }
  for (std::size_t b = 0; b < s.bones.size(); ++b) {
    const Eigen::VectorXd& f = level_f[static_cast<std::size_t>(s.bones[b].level)];
    SkeletonBone& bone = out.bones[b];
    bone.points.push_back(out.joints[static_cast<std::size_t>(bone.start_joint)].center);
    const auto& verts = bone_vertices[b];
    if (!verts.empty()) {
      double lo = INFINITY, hi = -INFINITY;
      for (std::int32_t v : verts) lo = std::min(lo, f[v]), hi = std::max(hi, f[v]);
      const int bins = std::max(1, bone_samples);
      std::vector<Eigen::Vector3d> sum(static_cast<std::size_t>(bins), Eigen::Vector3d::Zero());
      std::vector<double> weight(static_cast<std::size_t>(bins), 0);
      for (std::int32_t v : verts) {
        const int k = hi > lo ? std::min(bins - 1, static_cast<int>((f[v] - lo) / (hi - lo) * bins)) : 0;
        sum[static_cast<std::size_t>(k)] += w[v] * mesh.positions.row(v).transpose();
        weight[static_cast<std::size_t>(k)] += w[v];
      }
      for (int k = 0; k < bins; ++k) {
        if (weight[static_cast<std::size_t>(k)] > 0) bone.points.push_back(sum[static_cast<std::size_t>(k)] / weight[static_cast<std::size_t>(k)]);
      }
    }
    if (bone.end_joint >= 0) {
      bone.points.push_back(out.joints[static_cast<std::size_t>(bone.end_joint)].center);
    } else if (bone.tip_vertex >= 0) {
      bone.points.push_back(mesh.positions.row(bone.tip_vertex).transpose());
    }
  }
  // Segmentation (§5.5.5): areas (joints 0..J−1, bones J..) joined by the rules.
  const std::size_t J = out.joints.size();
  UnionFind seg(J + s.bones.size());
  for (std::size_t j = 0; j < J; ++j) {
    const SkeletonJoint& joint = out.joints[j];
    std::vector<std::int32_t> incident = joint.parent_bones;
    incident.insert(incident.end(), joint.child_bones.begin(), joint.child_bones.end());
    const auto jj = static_cast<std::int32_t>(j);
    if (incident.size() == 2) {  // no branching here: bone, joint, bone are one segment
      seg.unite(jj, static_cast<std::int32_t>(J) + incident[0]);
      seg.unite(jj, static_cast<std::int32_t>(J) + incident[1]);
    } else if (incident.size() == 1) {
      seg.unite(jj, static_cast<std::int32_t>(J) + incident[0]);
    } else if (joint.parent_bones.size() == 1 && joint.child_bones.size() >= 2) {
      seg.unite(jj, static_cast<std::int32_t>(J) + joint.parent_bones[0]);
    }
  }
  std::map<std::int32_t, std::int32_t> segment_id;
  out.vertex_segment.resize(V);
  for (std::size_t v = 0; v < V; ++v) {
    const std::int32_t a = s.area[v];
    const std::int32_t node = a >= 0 ? a : static_cast<std::int32_t>(J + bone_of(a));
    auto [it, fresh] = segment_id.emplace(seg.find(node), static_cast<std::int32_t>(segment_id.size()));
    out.vertex_segment[v] = it->second;
  }
  out.segments = static_cast<int>(segment_id.size());
  return out;
}

}  // namespace

Result<double> adf_mean_scale(const Eigenbasis& basis, double t, double area) {
  TS_ASSIGN_OR_RETURN(const double lambda1, first_nonzero_eigenvalue(basis));
  if (!(t > 0) || !(area > 0)) return Status(ErrorCode::kInvalidArgument, "ADF scale: t and the area must be positive");
  double sum = 0;
  for (Eigen::Index i = 0; i < basis.values.size(); ++i) sum += std::exp(-t * std::max(0.0, basis.values[i]) / lambda1);
  return sum / area;
}

Result<Skeleton> reeb_joints_and_bones(const Mesh& mesh, const Eigen::VectorXd& f, const ReebGraph& graph, double epsilon,
                                       int bone_samples) {
  if (f.size() != mesh.num_vertices() || graph.vertex_edge.size() != static_cast<std::size_t>(mesh.num_vertices())) {
    return Status(ErrorCode::kInvalidArgument, "skeleton: the function and the Reeb graph must have one value per vertex");
  }
  if (!(epsilon >= 0) || !std::isfinite(epsilon)) return Status(ErrorCode::kInvalidArgument, "skeleton: ε must be finite and ≥ 0");
  const Adjacency adj(mesh);
  Structure s = glue(decompose(f, graph, epsilon, 0), adj);
  Skeleton out = finish(mesh, s, {f}, {graph}, bone_samples);
  out.epsilon = epsilon;
  out.levels = 1;
  return out;
}

Result<Skeleton> adf_skeleton(const Mesh& mesh, const Eigenbasis& basis, const SkeletonOptions& options) {
  TS_RETURN_IF_ERROR(check_mesh(mesh));
  if (!(options.t > 0) || !(options.kappa > 0) || options.refinements < 0 || options.refinements > 8) {
    return Status(ErrorCode::kInvalidArgument, "skeleton: t and κ must be positive, refinements 0 … 8");
  }
  if (basis.vertices() != mesh.num_vertices()) return Status(ErrorCode::kInvalidArgument, "skeleton: the basis is for another mesh");
  const double area = surface_area(mesh);
  const Adjacency adj(mesh);
  std::vector<Eigen::VectorXd> level_f;
  std::vector<ReebGraph> level_graph;
  TS_ASSIGN_OR_RETURN(Eigen::VectorXd f, auto_diffusion(basis, options.t));
  TS_ASSIGN_OR_RETURN(ReebGraph g, reeb_graph(mesh, f));
  TS_ASSIGN_OR_RETURN(const double mu, adf_mean_scale(basis, options.t, area));
  const double eps = options.kappa * mu;
  Structure s = glue(decompose(f, g, eps, 0), adj);
  level_f.push_back(std::move(f));
  level_graph.push_back(std::move(g));
  double t = options.t;
  for (int k = 1; k <= options.refinements; ++k) {
    if (std::none_of(s.improvement.begin(), s.improvement.end(), [](bool b) { return b; })) break;
    t /= 2;
    auto fk = auto_diffusion(basis, t);
    if (!fk.ok()) break;  // the basis does not reach this scale: stop refining (levels says so)
    auto gk = reeb_graph(mesh, *fk);
    TS_RETURN_IF_ERROR(gk.status());
    TS_ASSIGN_OR_RETURN(const double mu_k, adf_mean_scale(basis, t, area));
    const Structure fine = glue(decompose(*fk, *gk, options.kappa * mu_k, k), adj);
    graft(s, fine, *fk, *gk, adj);
    level_f.push_back(std::move(*fk));
    level_graph.push_back(std::move(*gk));
  }
  Skeleton out = finish(mesh, s, level_f, level_graph, options.bone_samples);
  out.epsilon = eps;
  out.levels = static_cast<int>(level_f.size());
  return out;
}

}  // namespace turnstyle
