// Second chance for images that are not in the merged model (a cluster that failed or had too
// few common points): resection into the merged model on 2D-3D correspondences found through
// the feature matches with its registered images, then two-view triangulation of the new
// image's still-free matches. Repeated while images keep registering. The two steps are the
// mapper's own functions (ResectImage of mapper/registration.h, TriangulatePair of
// mapper/triangulator.h) with the same thresholds (RegisterRemainingOptions::mapper); only the
// gathering of correspondences is here, on a Reconstruction and a MatchSource instead of the
// mapper's incremental state.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "core/fields.h"
#include "mapper/mapper_options.h"
#include "parallel/match_source.h"
#include "scene/scene.h"

namespace psfm {

struct RegisterRemainingOptions {
  // The incremental mapper's thresholds, one set for both ways of registering an image:
  // abs_pose_min_num_inliers and abs_pose_max_error_px (resection), tri_max_error_px and
  // filter_min_tri_angle_deg (two-view triangulation). The pipeline passes its mapper options.
  IncrementalMapperOptions mapper;
  int max_passes = 3;               // passes over the remaining images
  uint64_t seed = 0;                // resection RANSAC streams derive from (seed, image id)
  void Check() const;               // throws InputError naming the bad field
};

// The field list (core/fields.h): JSON, round-trip test.
PSFM_VISIT_FIELDS(RegisterRemainingOptions) {
  PSFM_FIELD(mapper);
  PSFM_FIELD(max_passes);
  PSFM_FIELD(seed);
}

struct RegisterRemainingReport {
  std::vector<image_t> registered;            // in registration order
  std::map<image_t, std::string> failed;      // image -> reason of the last attempt
  size_t num_new_points = 0;
  size_t num_new_observations = 0;
};

// Tries every image of `candidates` that is not registered in *rec.
RegisterRemainingReport RegisterRemainingImages(const MatchSource& matches, const std::vector<image_t>& candidates,
                                                const RegisterRemainingOptions& options, Reconstruction* rec);

}  // namespace psfm
