// Triangulation stage: new points from the matches of a newly registered image, continuation
// of existing tracks, completion and merging of tracks after BA, re-triangulation after a
// global BA. Every added observation must reproject within options.tri_max_error_px.
// Researchers change the triangulation rule here.
#pragma once

#include <optional>
#include <set>
#include <vector>

#include "mapper/mapper_state.h"

namespace psfm {

struct TriangulationReport {
  size_t num_created = 0;    // new 3D points
  size_t num_continued = 0;  // observations added to existing points
  size_t num_merged = 0;     // pairs of points merged into one
};

// One observation of a point to triangulate: a registered image's pose and camera, the
// observed pixel and its normalized coordinates (z = 1).
struct TriangulationView {
  Rigid3d cam_from_world;
  const Camera* camera = nullptr;
  Eigen::Vector2d xy = Eigen::Vector2d::Zero();
  Eigen::Vector2d normalized = Eigen::Vector2d::Zero();
};

// The triangulation rule of the mapper and of the merge's second chance
// (parallel/register_remaining): Gauss–Newton refined DLT over the views with
// filter_min_tri_angle_deg (TriangulateViews); a view is kept when the point reprojects within
// tri_max_error_px (ViewFits). TriangulatePair: two views, both must fit.
std::optional<Eigen::Vector3d> TriangulateViews(const std::vector<TriangulationView>& views,
                                                const IncrementalMapperOptions& options);
bool ViewFits(const TriangulationView& view, const Eigen::Vector3d& xyz, const IncrementalMapperOptions& options);
std::optional<Eigen::Vector3d> TriangulatePair(const TriangulationView& a, const TriangulationView& b,
                                               const IncrementalMapperOptions& options);

// For every feature of the (registered) image without a 3D point: if a matched feature in a
// registered image has a point that reprojects within the threshold, the feature joins it
// (continuation); otherwise a new point is triangulated (Gauss–Newton refined DLT) from the
// matched features in registered images that have no point yet, keeping the views that
// reproject within the threshold and requiring filter_min_tri_angle_deg.
TriangulationReport TriangulateImage(image_t image_id, const IncrementalMapperOptions& options, MapperState* s);

// For the given points: adds the matched features of registered images that reproject within
// the threshold (track completion) and merges points linked by a match when the merged point
// (the track-weighted mean, else the longer track's point, else the shorter one's) reprojects
// within the threshold in every observation and no image would see it twice.
TriangulationReport CompleteAndMergeTracks(const std::set<point3D_t>& point_ids, const IncrementalMapperOptions& options,
                                           MapperState* s);

// TriangulateImage on every registered image (after a global BA).
TriangulationReport RetriangulateAll(const IncrementalMapperOptions& options, MapperState* s);

}  // namespace psfm
