// Lloyd k-means with k-means++ seeding on 128-D float descriptors, the kernel of the vocabulary
// tree's hierarchical k-means (vocab_tree.h). Deterministic for a seed, whatever the thread count.
#pragma once

#include <cstdint>
#include <vector>

#include "core/fields.h"
#include "retrieval/vocab_tree.h"

namespace psfm {

struct KMeansOptions {
  int num_clusters = 10;          // k, >= 1
  int max_iterations = 12;        // Lloyd iterations, >= 1
  double convergence_tol = 1e-4;  // stop when no centroid moves more than this (descriptor units, L2)
  uint64_t seed = 1;              // k-means++ random stream
  int num_threads = -1;           // assignment threads; <= 0 means all cores
};

// The field list (core/fields.h): round-trip test.
PSFM_VISIT_FIELDS(KMeansOptions) {
  PSFM_FIELD(num_clusters);
  PSFM_FIELD(max_iterations);
  PSFM_FIELD(convergence_tol);
  PSFM_FIELD(seed);
  PSFM_FIELD(num_threads);
}

struct KMeansResult {
  FloatDescriptors centroids;   // num_clusters rows (fewer when there are fewer distinct points)
  std::vector<int> assignment;  // per input index: row of `centroids`
  std::vector<int> sizes;       // points per centroid
  int iterations = 0;           // Lloyd iterations run
};

// Clusters the rows data.row(indices[i]). Requires !indices.empty(). Ties in the nearest-centroid
// search go to the lowest centroid index.
KMeansResult KMeans(const FloatDescriptors& data, const std::vector<uint32_t>& indices,
                    const KMeansOptions& options);

// Index of the row of `centroids` in [begin, end) nearest (squared L2) to `x`; lowest on ties.
int NearestCentroid(const FloatDescriptors& centroids, int begin, int end, const float* x);

}  // namespace psfm
