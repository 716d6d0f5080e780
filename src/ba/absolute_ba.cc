#include "ba/absolute_ba.h"

#include "core/check.h"

namespace psfm {

BundleAdjustmentSummary AbsoluteBundleAdjust(const BundleAdjustmentOptions& options,
                                             std::vector<ControlPointConstraint>* control_points,
                                             const std::vector<CameraCenterPrior>& center_priors,
                                             Reconstruction* rec) {
  PSFM_CHECK(control_points != nullptr && rec != nullptr);
  BundleAdjustmentOptions fixed_intrinsics = options;
  fixed_intrinsics.refine_intrinsics = false;
  BundleAdjustmentConfig config;
  for (image_t id : RegisteredImageIds(*rec)) config.variable_images.insert(id);
  config.fix_gauge = false;  // the priors fix the datum
  config.min_point_observations = 2;
  config.priors.control_points = control_points;
  config.priors.camera_centers = center_priors;
  config.priors.min_num_priors = kMinDatumPriors;
  BundleAdjustmentSummary summary = MakeBundleAdjuster(fixed_intrinsics)->Solve(config, rec);
  UpdateReprojectionErrors(rec);
  return summary;
}

}  // namespace psfm
