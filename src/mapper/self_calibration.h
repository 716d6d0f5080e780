// Self-calibration of the cameras in global bundle adjustments (issue 13), for images without
// a calibrated camera file. As mature mappers do, the intrinsics are refined only when the
// model constrains them, and only within physical bounds:
//   - only in global BAs (local BAs keep the intrinsics fixed), and only once the model has
//     min_num_images registered images; a camera needs min_num_observations observations;
//   - refined: one focal length (the prior's fy / fx is kept), radial k1 and k2; the principal
//     point only with refine_principal_point; k3, p1, p2 never;
//   - bounds after each calibrating BA: focal within [prior / max_focal_ratio, prior *
//     max_focal_ratio], |k1| <= max_abs_k1, |k2| <= max_abs_k2, the distortion monotonic out to
//     the image corners (the radial map r (1 + k1 r^2 + k2 r^4) must not fold back), the principal
//     point within max_principal_point_shift of the prior's;
//   - a camera that leaves its bounds is reset to its prior and fixed for the rest of the model
//     (frozen), and the BA is solved again with it fixed, so a degenerate geometry (a flat,
//     nadir block cannot separate focal length from flight height) falls back to the paper's
//     fixed intrinsics instead of drifting.
#pragma once

#include <map>
#include <set>
#include <string>
#include <vector>

#include "ba/bundle_adjustment.h"
#include "core/fields.h"
#include "scene/scene.h"

namespace psfm {

struct SelfCalibrationOptions {
  bool enabled = false;               // refine intrinsics (false: the paper's fixed intrinsics)
  int min_num_images = 8;             // registered images of the model before the first refinement
  int min_num_observations = 500;     // observations of a camera before it is refined
  double max_focal_ratio = 1.5;       // refined focal within [prior / r, prior * r] (r > 1)
  double max_abs_k1 = 0.5;            // |k1| bound (dimensionless; real lenses are within ~0.3)
  double max_abs_k2 = 0.5;            // |k2| bound
  bool refine_principal_point = false;     // also refine cx, cy in every calibrating BA
  double max_principal_point_shift = 0.05; // bound on the shift from the prior, fraction of max side
  // Without refine_principal_point: cx, cy are tried in a calibrating BA once the model has
  // principal_point_min_num_images images (again each time it has grown by
  // principal_point_retry_growth) and refined from then on when they stay within the bounds and
  // the reprojection RMSE drops by >= principal_point_min_gain (see PrincipalPointState).
  bool auto_principal_point = true;
  int principal_point_min_num_images = 8;
  double principal_point_retry_growth = 1.5;
  double principal_point_min_gain = 0.05;
  std::set<camera_t> fixed_camera_ids;     // never refined (e.g. calibrated on the WCDS model)
  void Check() const;                 // throws InputError naming the bad field
};

// The field list (core/fields.h): job-spec JSON, reuse key, round-trip test.
PSFM_VISIT_FIELDS(SelfCalibrationOptions) {
  PSFM_FIELD(enabled);
  PSFM_FIELD(min_num_images);
  PSFM_FIELD(min_num_observations);
  PSFM_FIELD(max_focal_ratio);
  PSFM_FIELD(max_abs_k1);
  PSFM_FIELD(max_abs_k2);
  PSFM_FIELD(refine_principal_point);
  PSFM_FIELD(max_principal_point_shift);
  PSFM_FIELD(auto_principal_point);
  PSFM_FIELD(principal_point_min_num_images);
  PSFM_FIELD(principal_point_retry_growth);
  PSFM_FIELD(principal_point_min_gain);
  PSFM_FIELD(fixed_camera_ids);
}

// The principal point of a nadir block over flat ground is not observable: a shift of it is
// absorbed by moving every camera sideways by shift x height / focal (one GSD per pixel), so
// growing a model with it free lets it drift. Where relief and the flight pattern constrain it,
// a fixed, wrong principal point bends the model by about its offset in GSD (with serpentine
// strips the sideways shifts flip with the heading, so no similarity removes them), and
// refining it only in the last BA is too late: the observations the wrong value made look like
// outliers have been filtered by then. So, with auto_principal_point, a calibrating BA of a
// model of >= principal_point_min_num_images images (after its usual solve, principal point
// fixed) solves again with cx, cy variable too, and keeps that result only if no camera leaves
// its bounds and the reprojection RMSE falls by >= principal_point_min_gain (an unobservable
// principal point explains next to nothing); from then on the model's BAs refine it.
struct PrincipalPointTrial {
  bool tried = false;        // a trial BA with cx, cy variable was solved
  bool kept = false;         // its result was kept (else the model is as before the trial)
  size_t num_images = 0;     // registered images of the model at the trial
  double rmse_before_px = 0; // reprojection RMSE with the principal point fixed
  double rmse_after_px = 0;  // ... with it refined (the trial)
  int num_iterations = 0;    // of the trial BA
  std::string reason;        // why not kept, or what was kept
};

// State of the automatic principal-point refinement of one model (MapperState, the merge).
struct PrincipalPointState {
  bool refined = false;           // a trial was kept: the model's calibrating BAs refine cx, cy
  size_t last_trial_images = 0;   // registered images at the last trial (0: none yet)
  PrincipalPointTrial last_trial; // the last trial's outcome
};

// Outcome of one camera's calibration so far.
struct CameraCalibration {
  Camera prior;
  Camera current;
  size_t num_observations = 0;
  bool refined = false;     // took part in at least one calibrating BA and kept its values
  bool frozen = false;      // left its bounds: reset to the prior and fixed
  std::string reason;       // why it was frozen or not refined
};

// Empty string if `camera` is within the bounds around `prior`, else the violated bound.
std::string CheckIntrinsicsBounds(const Camera& camera, const Camera& prior, const SelfCalibrationOptions& options);

// Observations per camera over the registered images of `rec`.
std::map<camera_t, size_t> CountCameraObservations(const Reconstruction& rec);

// A global BA over all registered images of `rec` that refines the eligible cameras (see the
// header comment): cameras are eligible when self-calibration is enabled, the model has enough
// images, the camera enough observations and it is neither fixed nor in *frozen. Cameras that
// leave the bounds are reset to `priors`, added to *frozen, and the BA is run again with them
// fixed. Returns the last BA's summary; *changed (optional) the cameras whose parameters differ
// from before the call. With *principal_point (optional) the principal point is refined or tried
// as PrincipalPointTrial describes (without it, only with options.refine_principal_point).
BundleAdjustmentSummary SelfCalibratingBundleAdjust(const BundleAdjustmentOptions& ba,
                                                    const SelfCalibrationOptions& options,
                                                    const std::map<camera_t, Camera>& priors,
                                                    std::set<camera_t>* frozen, Reconstruction* rec,
                                                    std::set<camera_t>* changed = nullptr,
                                                    PrincipalPointState* principal_point = nullptr);

// Per camera of `rec`: prior (from `priors`), current values, observations, refined / frozen.
std::map<camera_t, CameraCalibration> DescribeCalibration(const Reconstruction& rec,
                                                          const std::map<camera_t, Camera>& priors,
                                                          const std::set<camera_t>& frozen);

}  // namespace psfm
