// Spatial spread of a set of image points, used to rank initial pairs and next-best views.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "geometry/camera.h"

namespace psfm {

// Fraction (0..1) of cells of a 2^level x 2^level grid over the image that hold a feature,
// averaged over levels 1..num_levels with weight 2^level (COLMAP-like spread score).
double SpreadScore(const Camera& camera, const std::vector<Eigen::Vector2d>& pixels, int num_levels = 4);

}  // namespace psfm
