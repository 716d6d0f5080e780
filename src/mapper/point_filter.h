// Filtering of 3D points after BA: observations whose reprojection error exceeds
// options.filter_max_reproj_error_px (or that lie behind the camera) are removed, then points
// whose largest triangulation angle is below options.filter_min_tri_angle_deg.
#pragma once

#include <set>

#include "mapper/mapper_state.h"

namespace psfm {

// Filters the given points (those that still exist); returns the number of observations
// removed (a deleted point counts all of its observations).
size_t FilterPoints(const std::set<point3D_t>& point_ids, const IncrementalMapperOptions& options, MapperState* s);
// Filters every point of the model.
size_t FilterAllPoints(const IncrementalMapperOptions& options, MapperState* s);

}  // namespace psfm
