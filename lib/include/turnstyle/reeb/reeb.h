// Reeb graphs of per-vertex functions on triangle meshes (thesis §2.2, Algorithm 1) and the
// Reeb skeleton that embeds them (§2.2, §5.5.1).
#pragma once
#include <cstdint>
#include <vector>
#include <Eigen/Core>
#include "turnstyle/base/status.h"
#include "turnstyle/mesh/mesh.h"

namespace turnstyle {

/// One-ring type of a vertex (§2.2.1, Table 2.1): the link of v split into runs of lower and
/// upper neighbours (order by value, ties by index — the ε-perturbation that makes f Morse).
enum class VertexType : std::uint8_t { kRegular, kSource, kSink, kSaddle, kBoundary };
const char* vertex_type_name(VertexType type);

/// Critical points of the interior vertices; saddles counted with multiplicity (lower runs − 1).
/// On a closed surface sources − saddles + sinks = χ.
struct CriticalCounts {
  std::int64_t sources = 0, sinks = 0, saddles = 0, saddle_multiplicity = 0, boundary = 0;
};

struct ReebNode {
  std::int32_t vertex = -1;
  VertexType type = VertexType::kRegular;
  double value = 0.0;
};

struct ReebEdge {
  std::int32_t start = -1, end = -1;  ///< node ids; start has the lower value
  std::vector<std::int32_t> vertices;  ///< the regular vertices swept into it, by ascending value
};

/// The Reeb graph: nodes at the vertices where level-set components appear, vanish, split or
/// merge; edges between them. vertex_edge[v] is the edge v belongs to (a node vertex belongs
/// to the first edge leaving it, or for a sink to the edge it closes); triangle_edge[t] is the
/// edge holding the top of t (its level set just below its highest vertex), except that
/// pieces this leaves cut off from the rest of their edge's area near nodes go to the
/// neighbouring edge, so every edge's triangles are connected.
struct ReebGraph {
  std::vector<ReebNode> nodes;
  std::vector<ReebEdge> edges;
  std::vector<std::int32_t> vertex_edge, triangle_edge;
  std::vector<VertexType> vertex_types;
  CriticalCounts critical;
  int components = 0;  ///< connected components of the graph

  /// First Betti number of the graph: edges − nodes + components.
  std::int64_t loops() const {
    return static_cast<std::int64_t>(edges.size()) - static_cast<std::int64_t>(nodes.size()) + components;
  }
};

/// Reeb graph of `f` (one value per vertex) by the sweep of Algorithm 1: vertices in order;
/// at each vertex the level-set arcs just below and just above it are read off its incident
/// triangles; where one arc continues one edge the vertex is regular, otherwise the upper arcs
/// are grouped into level-set components by TraceLevelSetTriangles (walking the level set
/// through the active triangles) and the vertex becomes a node closing the edges below and
/// opening one edge per component above. Handles boundaries (open level sets) and
/// multi-saddles. Errors: a size mismatch, non-finite values, out-of-range or non-manifold
/// (three-face) edges.
Result<ReebGraph> reeb_graph(const Mesh& mesh, const Eigen::VectorXd& f);

/// The embedded graph: for every edge, the node position at each end and between them the
/// centroids of the edge's vertices in `samples` equal bins of value (the band between two
/// level sets, which converges to the level-set centroid as the mesh is refined).
struct ReebSkeleton {
  std::vector<std::vector<Eigen::Vector3d>> edge_points;  ///< per edge, from start to end
};
ReebSkeleton reeb_skeleton(const Mesh& mesh, const Eigen::VectorXd& f, const ReebGraph& graph, int samples = 8);

}  // namespace turnstyle
