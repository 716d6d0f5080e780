// Track completion across cluster boundaries after merging (before Algorithm 1's final BA).
// Each cluster triangulated only the matches among its own images, and fusing a cluster keeps
// one reference point per source point (merging.h FuseModel), so a true track seen by two
// clusters can end as two 3D points, and a match between images of different clusters whose
// features no cluster triangulated gives no point at all. Here the merged model gets a
// correspondence graph of the cross-model pairs (pairs whose two images no single input model
// registered together) and runs the incremental mapper's own track steps on it
// (mapper/triangulator.h, same thresholds):
//   1. CompleteAndMergeTracks on every point: observations matched across the boundary join
//      the point (within tri_max_error_px), points linked by a cross match merge when the
//      merged point fits every observation and no image would see it twice;
//   2. RetriangulateAll: free cross-matched features continue a track or make a new point;
//   3. CompleteAndMergeTracks again on every point (the new points may duplicate old ones).
#pragma once

#include <map>
#include <set>

#include "core/fields.h"
#include "mapper/mapper_options.h"
#include "parallel/match_source.h"
#include "scene/scene.h"

namespace psfm {

struct TrackCompletionOptions {
  bool enabled = true;
  // true: only pairs whose images share no input model (the boundary); false: every verified
  // pair among the registered images (the complete correspondence graph, more memory).
  bool cross_model_pairs_only = true;
  void Check() const {}
};

// The field list (core/fields.h): JSON, round-trip test (--track-completion of reconstruct sets
// both members from one word, so it is no FieldFlag).
PSFM_VISIT_FIELDS(TrackCompletionOptions) {
  PSFM_FIELD(enabled);
  PSFM_FIELD(cross_model_pairs_only);
}

struct TrackCompletionReport {
  size_t num_pairs = 0;        // pairs in the completion graph
  size_t num_matches = 0;      // their matches
  size_t num_merged = 0;       // pairs of 3D points joined into one (steps 1 and 3)
  size_t num_continued = 0;    // observations added to existing points
  size_t num_created = 0;      // new points from cross matches (step 2)
  size_t num_points_before = 0;
  size_t num_points_after = 0;
  double time_s = 0;
};

// `models_of` lists, per registered image, the input models (any ids) that registered it;
// images not listed (resected after merging) share no model with any image. `mapper` gives
// tri_max_error_px, filter_min_tri_angle_deg and num_threads.
TrackCompletionReport CompleteCrossModelTracks(const MatchSource& matches,
                                               const std::map<image_t, std::set<int>>& models_of,
                                               const TrackCompletionOptions& options,
                                               const IncrementalMapperOptions& mapper, Reconstruction* rec);

}  // namespace psfm
