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
  std::vector<image_t> wcds_images;             // the WCDS without isolated images (and, when it was
                                                // too small, its strongest neighbours), ascending
  size_t num_wcds_extension = 0;                // images added to the WCDS (see min_global_images)
  std::vector<std::vector<image_t>> clusters;   // clusters without isolated images, none empty
  std::vector<image_t> resection_only;          // isolated images, ascending
};

// Pure: splits the isolated vertices of `graph` off the WCDS and the clusters.
//
// min_global_images > 0: a global model of fewer images is grown to that many (or to its
// connected components' size) by adding, one at a time, the image outside it with the
// strongest edge (Eq. 2 weight; ties: the lower vertex) to an image inside it, as Prim's
// maximum spanning tree grows. On dense real match graphs the WCDS holds 1-4 images (any image
// dominates most others), too few to self-calibrate a camera (SelfCalibrationOptions::
// min_num_images), and the clusters then calibrate alone, differently, and do not agree
// within the merging threshold. The pipeline asks for 2 x min_num_images when it
// self-calibrates and for nothing (the paper's WCDS) otherwise.
JobPlan PlanJobImages(const MatchGraph& graph, const WcdsResult& wcds, const ClusteringResult& clusters,
                      size_t min_global_images = 0);

}  // namespace psfm
