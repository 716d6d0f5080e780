// Second chance for images that are not in the merged model (a cluster that failed or had too
// few common points): resection into the merged model on 2D-3D correspondences found through
// the feature matches with its registered images, then two-view triangulation of the new
// image's still-free matches. Repeated while images keep registering.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "parallel/match_source.h"
#include "scene/scene.h"

namespace psfm {

struct RegisterRemainingOptions {
  int min_num_inliers = 30;         // resection: minimum 2D-3D inliers
  double max_error_px = 8;          // resection RANSAC threshold, pixels
  double tri_max_error_px = 4;      // triangulation: maximum reprojection error, pixels
  double tri_min_angle_deg = 1.5;   // triangulation: minimum ray angle, degrees
  int max_passes = 3;               // passes over the remaining images
  uint64_t seed = 0;                // resection RANSAC streams derive from (seed, image id)
  void Check() const;               // throws InputError naming the bad field
};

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
