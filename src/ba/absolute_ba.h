// Absolute bundle adjustment (paper section IV-E.2): the reprojection error of every 3D point
// (Eq. 1) plus absolute constraints that fix the datum, with intrinsics held constant:
//   - control points: extra 3D points with their own image observations (reprojection
//     residuals) and a position prior (X - X_surveyed) / sigma per axis (PositionPriorCost);
//   - camera-centre priors (GPS): (C - C_gps) / sigma per axis with C = -R^T t.
// All coordinates are in one local metric frame (coordinates.h). The reconstruction should
// already be roughly aligned to that frame (a similarity on the same constraints).
#pragma once

#include <vector>

#include <Eigen/Core>

#include "ba/bundle_adjustment.h"
#include "core/types.h"
#include "scene/scene.h"

namespace psfm {

struct AbsoluteBundleAdjustmentOptions {
  LossType loss = LossType::kCauchy;  // robust loss on tie-point reprojection residuals
  double loss_scale_px = 1.0;         // robust-loss scale, pixels
  int max_iterations = 100;           // Levenberg–Marquardt iterations
  double function_tolerance = 1e-8;   // relative cost change that stops the solver
  int num_threads = 1;                // Ceres threads; <= 0: all cores
  void Check() const;                 // throws InputError naming the bad field
};

struct ControlPointObservation {
  image_t image_id = kInvalidImageId;
  Eigen::Vector2d xy = Eigen::Vector2d::Zero();  // pixels
};

// One ground control point in the adjustment. xyz is the variable (in: initial value, out:
// adjusted); the prior is applied when has_prior (control points; check points are never
// passed to the adjustment).
struct ControlPointConstraint {
  std::vector<ControlPointObservation> observations;  // registered images only
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero();      // local frame, metres
  bool has_prior = true;
  Eigen::Vector3d prior_xyz = Eigen::Vector3d::Zero();        // surveyed, local frame, metres
  Eigen::Vector3d prior_sigma_m = Eigen::Vector3d::Constant(0.02);  // per axis, metres
};

struct CameraCenterPrior {
  image_t image_id = kInvalidImageId;                          // a registered image
  Eigen::Vector3d center = Eigen::Vector3d::Zero();            // local frame, metres
  Eigen::Vector3d sigma_m = Eigen::Vector3d::Constant(3.0);    // per axis, metres
};

// Runs the adjustment on every registered image and every 3D point of `rec` (both updated in
// place) and on the control points (xyz updated). Fails (success = false, message) without a
// datum: fewer than 3 prior-carrying control points and fewer than 3 camera-centre priors.
// Reported RMSEs are over the tie-point reprojection residuals, pixels.
BundleAdjustmentSummary AbsoluteBundleAdjust(const AbsoluteBundleAdjustmentOptions& options,
                                             std::vector<ControlPointConstraint>* control_points,
                                             const std::vector<CameraCenterPrior>& center_priors,
                                             Reconstruction* rec);

}  // namespace psfm
