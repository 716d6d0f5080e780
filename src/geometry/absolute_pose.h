// Calibrated absolute pose: OpenGV P3P (Kneip) inside RANSAC, then non-linear refinement of
// the reprojection error on the inliers.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "geometry/ransac.h"
#include "geometry/rigid.h"

namespace psfm {

struct AbsolutePoseReport {
  bool success = false;
  Rigid3d cam_from_world;
  std::vector<char> inlier_mask;
  size_t num_inliers = 0;
  int num_iterations = 0;
};

// bearings[i] (unit vector, camera frame) observes points_world[i]. options.max_error is an
// angular error in radians (pixel threshold / focal length in pixels).
// Residual: the angle between bearing and the direction to the point (points behind the camera
// are never inliers). RANSAC over P3P samples (EPnP refits on the inliers), RefineAbsolutePose
// on the inliers (loss scale max_error), then the final inlier mask. success needs at least
// max(options.min_num_inliers, 4) final inliers and inlier points that are not collinear.
AbsolutePoseReport EstimateAbsolutePose(const std::vector<Eigen::Vector3d>& bearings,
                                        const std::vector<Eigen::Vector3d>& points_world,
                                        const RansacOptions& options);

// Non-linear refinement of a pose on given correspondences (all treated as inliers), Cauchy
// loss scaled by `loss_scale` (radians). Returns the refined pose.
Rigid3d RefineAbsolutePose(const Rigid3d& initial, const std::vector<Eigen::Vector3d>& bearings,
                           const std::vector<Eigen::Vector3d>& points_world, double loss_scale);

}  // namespace psfm
