// Feature tracks: union–find over the verified matches of a MapperInput (paper section III-A:
// "pair-wise feature matches are first tied to generate tracks"). A connected component that
// holds two or more features of one image is inconsistent (an outlier match chained two
// points); it is cleaned deterministically by dropping every feature of each conflicting image
// from the component. The incremental mapper itself works on the correspondence graph
// (correspondence_graph.h) and checks every observation geometrically, so it is robust to the
// outlier matches that make union–find tracks merge; tracks serve statistics and merging.
#pragma once

#include <cstddef>
#include <vector>

#include "scene/mapper_input.h"
#include "scene/scene.h"

namespace psfm {

struct FeatureTracks {
  // Each track: >= 2 elements, at most one per image, sorted by (image_id, point2D_idx).
  // Tracks are ordered by their first element.
  std::vector<std::vector<TrackElement>> tracks;
  size_t num_conflicting_components = 0;  // components that held two features of one image
  size_t num_dropped_elements = 0;        // features removed by the cleaning
};

// Builds the tracks of all matches in `input`. Throws InputError naming the pair when a match
// refers to an image not in input.images or to a keypoint index out of range.
FeatureTracks BuildTracks(const MapperInput& input);

}  // namespace psfm
