// Which images go to which reconstruction job of the parallel pipeline: the WCDS images (the
// global model), the normalized-cut clusters, and the images that go to no job at all.
// An image without any edge of the match graph (no pair with >= min_num_inliers verified
// inliers, e.g. 50) cannot start or grow a model of its own: as a "cluster of one" it gives
// no model and, inside the WCDS job, a second model that never merges. Such images are
// left out of every job and registered afterwards by resection into the merged model through
// their weaker matches (MergeClusters' resection pass), or reported as failed with the reason.
#pragma once

#include <vector>

#include "core/types.h"
#include "parallel/match_graph.h"
#include "parallel/normalized_cut.h"
#include "parallel/wcds.h"

namespace psfm {

struct JobPlan {
  std::vector<image_t> wcds_images;             // the WCDS without isolated images, ascending
  std::vector<std::vector<image_t>> clusters;   // clusters without isolated images, none empty
  std::vector<image_t> resection_only;          // isolated images, ascending
};

// Pure: splits the isolated vertices of `graph` off the WCDS and the clusters.
JobPlan PlanJobImages(const MatchGraph& graph, const WcdsResult& wcds, const ClusteringResult& clusters);

}  // namespace psfm
