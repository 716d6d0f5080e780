// Absolute bundle adjustment (paper section IV-E.2): a configuration of the common bundle
// adjuster (ba/bundle_adjustment.h, any backend) — every registered image and every 3D point
// seen by at least two of them variable, intrinsics constant, no gauge fixing, and the datum
// fixed by the priors of BundleAdjustmentPriors:
//   - control points: extra 3D points with their own image observations (reprojection
//     residuals) and a position prior (X - X_surveyed) / sigma per axis;
//   - camera-centre priors (GPS): (C - C_gps) / sigma per axis with C = -R^T t.
// All coordinates are in one local metric frame (coordinates.h). The reconstruction should
// already be roughly aligned to that frame (a similarity on the same constraints).
#pragma once

#include <vector>

#include "ba/bundle_adjustment.h"
#include "scene/scene.h"

namespace psfm {

// BundleAdjustmentOptions with the absolute BA's defaults (more iterations, a tighter
// tolerance, sparse Schur at any size). refine_intrinsics is ignored: intrinsics stay fixed.
struct AbsoluteBundleAdjustmentOptions : BundleAdjustmentOptions {
  AbsoluteBundleAdjustmentOptions() {
    max_iterations = 100;
    function_tolerance = 1e-8;
    ceres.solver = BASolver::kSparseSchur;
  }
};

// The field list (core/fields.h): the base's fields (only the defaults differ).
PSFM_VISIT_FIELDS(AbsoluteBundleAdjustmentOptions) { PSFM_BASE_FIELDS(BundleAdjustmentOptions); }

// Fewer control-point priors + camera-centre priors than this: no datum, nothing is solved.
constexpr size_t kMinDatumPriors = 3;

// Runs the adjustment on every registered image and every 3D point of `rec` (both updated in
// place) and on the control points (xyz updated). Fails (success = false, message) without a
// datum: fewer than kMinDatumPriors priors in total (prior-carrying control points and
// camera-centre priors of images in the problem). Reported RMSEs are over the tie-point
// reprojection residuals, pixels.
BundleAdjustmentSummary AbsoluteBundleAdjust(const BundleAdjustmentOptions& options,
                                             std::vector<ControlPointConstraint>* control_points,
                                             const std::vector<CameraCenterPrior>& center_priors,
                                             Reconstruction* rec);

}  // namespace psfm
