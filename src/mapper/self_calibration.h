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
  bool refine_principal_point = false;     // also refine cx, cy (off: a UAV block hardly fixes it)
  double max_principal_point_shift = 0.05; // bound on the shift from the prior, fraction of max side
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
  PSFM_FIELD(fixed_camera_ids);
}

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
// fixed. *calibration (optional) receives each camera's state. Returns the last BA's summary;
// *changed (optional) the cameras whose parameters differ from before the call.
BundleAdjustmentSummary SelfCalibratingBundleAdjust(const BundleAdjustmentOptions& ba,
                                                    const SelfCalibrationOptions& options,
                                                    const std::map<camera_t, Camera>& priors,
                                                    std::set<camera_t>* frozen, Reconstruction* rec,
                                                    std::set<camera_t>* changed = nullptr);

// Per camera of `rec`: prior (from `priors`), current values, observations, refined / frozen.
std::map<camera_t, CameraCalibration> DescribeCalibration(const Reconstruction& rec,
                                                          const std::map<camera_t, Camera>& priors,
                                                          const std::set<camera_t>& frozen);

}  // namespace psfm
