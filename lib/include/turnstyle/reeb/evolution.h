// Tracking the Reeb graphs of the normalized ADF across scales (thesis chapter 6): graphs at
// t = t₀, t₀·r, … (73 samples from 0.01 to 10 by default, one eigenbasis for all), consecutive
// graphs matched edge to edge by vertex voting (§6.4.1) with an adjacency-consistency check
// that inserts intermediate graphs, matched edges chained into diffusion-evolving edges
// (§6.4.2), their best scale, total edge length and lifespan (§6.5), (θ, σ)-salient regions
// and the region distance used for retrieval (§6.6).
#pragma once
#include <cmath>
#include <cstdint>
#include <vector>
#include "turnstyle/base/status.h"
#include "turnstyle/mesh/mesh.h"
#include "turnstyle/reeb/reeb.h"
#include "turnstyle/spectral/spectral.h"

namespace turnstyle {

struct EvolutionOptions {
  double t_start = 0.01, t_end = 10.0, factor = 1.1;  ///< the time samples (§6.6: 73 of them)
  double phi = 0.56;              ///< vote share both ways for a correspondence (> 1/2: a bijection)
  double min_edge_length = 1e-3;  ///< shorter edges (ÂDF difference of the ends) stay unmatched
  int max_intermediate_depth = 3; ///< recursion of intermediate graphs where adjacency disagrees
};

/// Edge correspondences between two Reeb graphs of the same mesh: match[a] is the edge of the
/// second graph matched to edge a of the first, or −1.
struct EdgeMatching {
  std::vector<std::int32_t> match;
};

/// §6.4.1's voting: every vertex votes for (its edge in a, its edge in b); a ↔ b when the
/// votes exceed φ of both edges' vertices and both edges are at least min_edge_length long.
EdgeMatching vote_edges(const ReebGraph& a, const ReebGraph& b, double phi, double min_edge_length);

/// Whether matched edges keep their adjacency once unmatched edges are contracted (§6.4.1):
/// two matched edges share an end in one graph exactly when their partners do in the other.
bool matching_consistent(const ReebGraph& a, const ReebGraph& b, const EdgeMatching& m);

/// A diffusion-evolving Reeb edge: one edge per sample from first_sample to last_sample.
struct EvolvingEdge {
  int first_sample = 0, last_sample = 0;
  std::vector<std::int32_t> edges;  ///< the Reeb edge at each sample of the lifespan
  std::vector<double> lengths;      ///< its length (ÂDF difference of the ends) there
  int best_sample = 0;              ///< best scale (Definition 6.1), as a sample index
  double total_edge_length = 0;     ///< Definition 6.2
  std::vector<std::int32_t> best_region;  ///< vertices of the edge at the best scale (Definition 6.3)
};

struct Evolution {
  std::vector<double> times;
  std::vector<std::int32_t> graph_edges;   ///< edges of the graph at each sample
  std::vector<std::int32_t> intermediate;  ///< intermediate graphs inserted before each sample
  std::vector<EvolvingEdge> tracks;
  /// log₁₀(t_d / t_b) of a track: its lifespan in decades of time.
  double lifespan(const EvolvingEdge& e) const {
    return std::log10(times[static_cast<std::size_t>(e.last_sample)] / times[static_cast<std::size_t>(e.first_sample)]);
  }
};

/// The normalized ADF's Reeb graph at every time sample and the tracks through them; ÂDF is
/// taken on the shape scaled to unit area (ÂDF · A, mean value 1), so lengths, σ and the
/// tracks are the same for a scaled copy. The basis
/// must reach the smallest time (adf_eigenbasis for t_start); the error says so otherwise.
Result<Evolution> track_reeb_evolution(const Mesh& mesh, const Eigenbasis& basis, const EvolutionOptions& options = {});

/// Definition 6.4: the tracks with lifespan log₁₀(t_d / t_b) > θ and total edge length > σ
/// (θ = 1/2, σ = 0.01 in §6.6), as indices into evolution.tracks, by descending total length.
/// (Printed as t_d / t_b > θ, which every track passes with θ = 1/2 since t_d ≥ t_b; on the
/// logarithmic time axis the thesis samples, the lifespan in decades is the reading that filters.)
std::vector<std::int32_t> salient_regions(const Evolution& evolution, double theta = 0.5, double sigma = 0.01);

/// §6.6's retrieval distance: √(ΔTEL² + α ΔBS²), the best scale as a sample index.
double salient_distance(const EvolvingEdge& a, const EvolvingEdge& b, double alpha = 64.0);

}  // namespace turnstyle
