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

// One 2D–3D correspondence of an image being resected.
struct Correspondence2D3D {
  point2D_t idx = 0;                                      // feature of the image
  point3D_t point3D_id = kInvalidPoint3DId;
  Eigen::Vector2d normalized = Eigen::Vector2d::Zero();   // the feature, normalized (z = 1)
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero();          // the point
  bool available = true;  // false: the feature already has a point, or the point sees the image
};

struct ResectionResult {
  bool success = false;
  Rigid3d cam_from_world;
  size_t num_inliers = 0;
  std::string reason;           // why it failed
  std::vector<size_t> accepted; // correspondences to add as observations, best first
};

// The resection of the mapper and of the merge's second chance (parallel/register_remaining):
// P3P RANSAC + refinement on the correspondences with abs_pose_max_error_px and
// abs_pose_min_num_inliers; then the available inliers that reproject within
// abs_pose_max_error_px (xy: the image's keypoints), one per feature and one per point, the
// smallest error first. `seed` is the caller's RANSAC stream.
ResectionResult ResectImage(const std::vector<Correspondence2D3D>& corrs, const Camera& camera,
                            const std::vector<Point2D>& points2D, const IncrementalMapperOptions& options,
                            uint64_t seed);

// Registers the image: pose from the 2D–3D correspondences through its matches with
// registered images, then one observation per inlier (one feature per point, one point per
// feature, the smallest reprojection error wins). On failure the state is unchanged except
// for the trial counters.
RegistrationReport RegisterNextImage(image_t image_id, const IncrementalMapperOptions& options, MapperState* s);

}  // namespace psfm
