// Weighted connected dominating set (WCDS) of the match graph: the images of the global model
// (paper section III-C.1, Algorithm 1 "WCDSExtraction"). With R_vw = 1 it is the classical greedy
// MCDS of Guha & Khuller (white/gray/black colouring).
//   1. all vertices white; the current vertex v* is the one with the most white neighbours;
//   2. scan v* (black) and mark its white neighbours gray;
//   3. next v* = the gray vertex with the largest importance (Eq. 5-6)
//        w_ver = R_vw * N_ngb / N_max_ngb + (1 - R_vw) * w_ij
//      N_ngb = white neighbours of the gray vertex now, N_max_ngb = the largest number of white
//      neighbours of any vertex in the initial graph (its maximum degree), w_ij = the largest
//      edge weight from the gray vertex to a black vertex;
//      candidates are the gray vertices that still have a white neighbour (N_ngb > 0): scanning
//      one without dominates nothing new and only grows the set. This is Guha & Khuller's rule
//      (a vertex of zero gain is never scanned) and leaves Eq. 5 to rank the useful candidates.
//      While a white vertex remains, one is adjacent to a gray vertex (a white vertex next to a
//      black one would have been marked gray), so a candidate always exists and the set stays
//      connected (each scanned vertex is adjacent to a black one) and dominating. On real match
//      graphs, whose edge weights are high and close to each other, the paper's literal rule
//      (every gray vertex a candidate) lets the edge term outweigh w_ngb once few white
//      vertices remain and selects most of the graph (91.6% of a 167-image survey, against 26%
//      with the restriction); `only_extending_vertices = false` gives that literal rule;
//   4. repeat 2-3 until no white vertex remains; the black vertices are the set.
// Ties (equal counts or importances) go to the lowest vertex index, i.e. the lowest image id.
// A disconnected graph is processed per connected component (one start vertex each); the union
// of the per-component sets is returned. An isolated vertex is its own dominating set.
#pragma once

#include <vector>

#include "core/fields.h"
#include "core/types.h"
#include "parallel/match_graph.h"

namespace psfm {

struct WcdsOptions {
  double vertex_weight_ratio = 0.5;  // R_vw of Eq. 5, in [0, 1]; 1 gives the classical MCDS
  bool only_extending_vertices = true;  // step 3 candidates: gray vertices with a white neighbour
  void Check() const;                // throws InputError naming the bad field
};

// The field list (core/fields.h): wcds.json, the CLI flags (tools/field_flags.h), round-trip test.
PSFM_VISIT_FIELDS(WcdsOptions) {
  PSFM_FIELD(vertex_weight_ratio);
  PSFM_FIELD(only_extending_vertices);
}

struct WcdsComponent {
  std::vector<int> vertices;  // the component, ascending vertex indices
  std::vector<int> black;     // its dominating set, in selection order (black[0] = start vertex)
};

struct WcdsResult {
  std::vector<int> vertices;        // the whole set, ascending vertex indices
  std::vector<image_t> image_ids;   // the same, as image ids
  std::vector<WcdsComponent> components;  // in ConnectedComponents order (largest first)
  int max_white_neighbors = 0;      // N_max_ngb
  double selected_ratio = 0;        // |set| / |V| (paper Fig. 8a); 0 for an empty graph
};

WcdsResult ExtractWcds(const MatchGraph& graph, const WcdsOptions& options);

// True when `set` (vertex indices) induces a connected subgraph and every vertex of
// `component` is in `set` or adjacent to a vertex of it. An empty set is valid only for an
// empty component.
bool IsConnectedDominatingSet(const MatchGraph& graph, const std::vector<int>& component,
                              const std::vector<int>& set);

// A plain greedy dominating set (not necessarily connected), the size reference of a CDS:
// repeatedly takes the vertex that dominates the most undominated vertices (itself included),
// ties to the lowest index. Ascending vertex indices.
std::vector<int> GreedyDominatingSet(const MatchGraph& graph);

nlohmann::json WcdsToJson(const MatchGraph& graph, const WcdsResult& result, const WcdsOptions& options);

}  // namespace psfm
