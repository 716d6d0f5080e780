#include "mapper/mapper_options.h"

#include <string>

#include "core/check.h"
#include "mapper/next_view_policy.h"

namespace psfm {

void IncrementalMapperOptions::Check() const {
  auto fail = [](const char* field, const char* rule) {
    throw InputError(std::string("IncrementalMapperOptions.") + field + " must be " + rule);
  };
  if (min_num_matches < 1) fail("min_num_matches", ">= 1");
  if (init_min_num_inliers < 5) fail("init_min_num_inliers", ">= 5");
  if (!(init_min_tri_angle_deg >= 0)) fail("init_min_tri_angle_deg", ">= 0");
  if (abs_pose_min_num_inliers < 4) fail("abs_pose_min_num_inliers", ">= 4");
  if (!(abs_pose_max_error_px > 0)) fail("abs_pose_max_error_px", "> 0");
  if (!(filter_max_reproj_error_px > 0)) fail("filter_max_reproj_error_px", "> 0");
  if (!(filter_min_tri_angle_deg >= 0)) fail("filter_min_tri_angle_deg", ">= 0");
  if (!(tri_max_error_px > 0)) fail("tri_max_error_px", "> 0");
  if (!(global_ba_growth > 0)) fail("global_ba_growth", "> 0");
  if (global_ba_min_interval < 0) fail("global_ba_min_interval", ">= 0");
  if (intermediate_ba_max_iterations < 1) fail("intermediate_ba_max_iterations", ">= 1");
  if (!(intermediate_ba_function_tolerance >= 0)) fail("intermediate_ba_function_tolerance", ">= 0");
  if (!(local_ba_function_tolerance >= 0)) fail("local_ba_function_tolerance", ">= 0");
  if (local_ba_num_images < 1) fail("local_ba_num_images", ">= 1");
  if (max_reg_trials < 1) fail("max_reg_trials", ">= 1");
  if (min_model_size < 2) fail("min_model_size", ">= 2");
  if (init_max_num_trials < 1) fail("init_max_num_trials", ">= 1");
  if (!(init_max_error_px > 0)) fail("init_max_error_px", "> 0");
  if (local_ba_max_iterations < 1) fail("local_ba_max_iterations", ">= 1");
  if (min_num_visible_to_try < 0) fail("min_num_visible_to_try", ">= 0");
  if (!FindNextViewPolicy(next_view_policy)) fail("next_view_policy", "a policy of next_view_policy.cc");
  ba.Check();
  self_calibration.Check();
}

}  // namespace psfm
