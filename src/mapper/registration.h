// Next-best view and image registration (paper section III-A: "the next-best image that
// observes the largest number of resumed 3D points"). Candidates are ranked by the number of
// visible triangulated points weighted by their spread over the image; registration is
// absolute pose (OpenGV P3P + RANSAC + non-linear refinement) on the 2D–3D correspondences.
#pragma once

#include <string>
#include <vector>

#include "mapper/mapper_state.h"

namespace psfm {

// Unregistered, unused images with enough visible points and registration trials left, best
// first by the score of options.next_view_policy (next_view_policy.h; ties: smaller id). An
// image that failed is offered again only once its visible count grew by 20%.
std::vector<image_t> RankNextImages(const MapperState& s, const IncrementalMapperOptions& options);

struct RegistrationReport {
  bool success = false;
  size_t num_correspondences = 0;  // 2D–3D correspondences found
  size_t num_inliers = 0;
  size_t num_observations = 0;     // observations added to the model
  std::string reason;              // why it failed
};

// Registers the image: pose from the 2D–3D correspondences through its matches with
// registered images, then one observation per inlier (one feature per point, one point per
// feature, the smallest reprojection error wins). On failure the state is unchanged except
// for the trial counters.
RegistrationReport RegisterNextImage(image_t image_id, const IncrementalMapperOptions& options, MapperState* s);

}  // namespace psfm
