// Ground-truth image overlap of a planned survey (synth/survey.h): which images see the same
// ground. This is the truth that pair selection (retrieval, GPS neighbours) is measured against.
#pragma once

#include <cstddef>
#include <vector>

#include "synth/render.h"
#include "synth/survey.h"

namespace psfm {

// Share of a grid_x x grid_y grid of image i's pixel centres whose first surface hit is visible
// (inside, not occluded) in image j. 0 when no ray of image i hits the scene. Not symmetric.
double RenderedOverlap(const Survey& survey, const TerrainRenderer& renderer, size_t i, size_t j, int grid_x = 16,
                       int grid_y = 12);

struct OverlapPair {
  size_t i = 0, j = 0;  // plan image indices, i < j
  double overlap = 0;   // mean of RenderedOverlap(i, j) and RenderedOverlap(j, i)
};

// Every pair whose mean two-way overlap is >= min_overlap, sorted by (i, j). Pairs whose ground
// footprints (bounding boxes of the grid's hits, grown by one grid cell) do not intersect are
// not ray-cast. Deterministic
// and independent of num_threads (<= 0: all cores).
std::vector<OverlapPair> OverlappingPairs(const Survey& survey, const TerrainRenderer& renderer, double min_overlap,
                                          int num_threads = 0);

}  // namespace psfm
