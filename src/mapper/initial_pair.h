// Initial pair of a model (paper section III-A: "two seed images that have a large enough
// intersection angle and a sufficient number of well-distributed matches"). Candidates are
// ranked by number of matches times their spatial spread; each is tried with the relative
// pose kernel (OpenGV 5-point RANSAC) and two-view triangulation, then a BA of the pair.
#pragma once

#include <set>
#include <utility>
#include <vector>

#include "mapper/mapper_state.h"

namespace psfm {

// Candidate pairs (a < b) among images that are neither registered nor used, best first,
// excluding `tried`; at most options.init_max_num_trials entries.
std::vector<std::pair<image_t, image_t>> RankInitialPairs(const MapperState& s, const IncrementalMapperOptions& options,
                                                          const std::set<std::pair<image_t, image_t>>& tried);

// Tries to start the model from (a, b): relative pose, triangulation of the inliers (median
// angle >= init_min_tri_angle_deg), BA of the two images. On success the two images are
// registered and the points added; on failure the state is unchanged and false is returned.
bool TryInitialPair(image_t a, image_t b, const IncrementalMapperOptions& options, MapperState* s);

}  // namespace psfm
