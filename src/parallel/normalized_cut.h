// Scene clustering by recursive normalized cut (Shi & Malik 2000; paper section III-C.2):
// every subgraph larger than `cluster_size` images is bisected along the second-smallest
// generalized eigenvector of (D - W) x = lambda D x, i.e. x = D^-1/2 y with y the eigenvector of
// the second-largest eigenvalue of D^-1/2 W D^-1/2 (Spectra Lanczos on the sparse matrix; a dense
// eigensolver only below `dense_max_vertices`). The split point is the threshold of the sorted
// eigenvector with the smallest Ncut(A, B) = cut(A,B)/assoc(A,V) + cut(A,B)/assoc(B,V).
// A disconnected (sub)graph is first split into its connected components. Afterwards clusters
// smaller than min_cluster_fraction * cluster_size are merged into the neighbouring cluster they
// are most strongly connected to (total edge weight) when the merged size stays within the limit.
// Result: clusters that do not overlap, cover every vertex, are each connected, and have at
// most `cluster_size` vertices. Deterministic (fixed start vector, index tie-breaking).
#pragma once

#include <vector>

#include <nlohmann/json.hpp>

#include "core/fields.h"
#include "parallel/match_graph.h"

namespace psfm {

struct NormalizedCutOptions {
  int cluster_size = 100;             // maximum images per cluster, >= 1
  double min_cluster_fraction = 0.1;  // clusters below this fraction of cluster_size are merged when possible, [0, 1]
  int dense_max_vertices = 20;        // subgraphs with fewer vertices use a dense eigensolver, >= 3
  int max_eigen_iterations = 1000;    // Lanczos restarts, >= 1
  double eigen_tolerance = 1e-8;      // relative eigenvalue tolerance of Spectra, > 0
  void Check() const;                 // throws InputError naming the bad field
};

// The field list (core/fields.h): the CLI flags (tools/field_flags.h), round-trip test.
PSFM_VISIT_FIELDS(NormalizedCutOptions) {
  PSFM_FIELD(cluster_size);
  PSFM_FIELD(min_cluster_fraction);
  PSFM_FIELD(dense_max_vertices);
  PSFM_FIELD(max_eigen_iterations);
  PSFM_FIELD(eigen_tolerance);
}

struct ClusteringResult {
  std::vector<std::vector<int>> clusters;  // ascending vertex indices; ordered by first vertex
  std::vector<int> cluster_of_vertex;      // vertex index -> cluster index
  int num_bisections = 0;                  // spectral cuts performed
  int num_eigen_fallbacks = 0;             // Lanczos failures solved densely instead
  int num_merges = 0;                      // tiny clusters merged into a neighbour
};

ClusteringResult NormalizedCutClustering(const MatchGraph& graph, const NormalizedCutOptions& options);

// Ncut(A, V \ A) of the subgraph induced by `subset`, for the vertices with in_a[v] = true.
double NormalizedCutValue(const MatchGraph& graph, const std::vector<int>& subset, const std::vector<char>& in_a);

// {"cluster_size", "num_clusters", "clusters": [{"id", "size", "image_ids"}]}
nlohmann::json ClustersToJson(const MatchGraph& graph, const ClusteringResult& result,
                              const NormalizedCutOptions& options);

}  // namespace psfm
