// Calibrated relative pose from bearing vectors: OpenGV 5-point (Stewenius) inside RANSAC, a
// cheirality test to pick among the solutions, then non-linear refinement on the inliers.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "geometry/ransac.h"
#include "geometry/rigid.h"

namespace psfm {

struct RelativePoseReport {
  bool success = false;
  Rigid3d cam2_from_cam1;          // |translation| = 1
  std::vector<char> inlier_mask;   // per correspondence
  size_t num_inliers = 0;
  int num_iterations = 0;
};

// bearings1[i] <-> bearings2[i] are unit vectors in each camera frame. options.max_error is in
// radians of angular (Sampson-like) error; typically pixel_threshold / focal_px.
// Steps: RANSAC over 5-point samples (8-point refits on the inliers), pose refinement with a
// Cauchy loss of scale max_error, then the final inliers: squared Sampson angular error
// (geometry/essential.h) <= max_error^2 and positive depths in both cameras. success needs
// at least max(options.min_num_inliers, 6) final inliers. Deterministic for options.seed.
RelativePoseReport EstimateRelativePose(const std::vector<Eigen::Vector3d>& bearings1,
                                        const std::vector<Eigen::Vector3d>& bearings2,
                                        const RansacOptions& options);

}  // namespace psfm
