#include "mapper/mapper_options.h"

#include <functional>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "core/check.h"

namespace psfm {
namespace {

TEST(IncrementalMapperOptions, DefaultsPassCheck) { EXPECT_NO_THROW(IncrementalMapperOptions().Check()); }

// Every rule of Check() rejects a value just outside it, with a message naming the field.
TEST(IncrementalMapperOptions, CheckNamesTheFieldOfEachViolatedRule) {
  using Set = std::function<void(IncrementalMapperOptions*)>;
  const std::vector<std::pair<std::string, Set>> cases = {
      {"min_num_matches", [](auto* o) { o->min_num_matches = 0; }},
      {"init_min_num_inliers", [](auto* o) { o->init_min_num_inliers = 4; }},
      {"init_min_tri_angle_deg", [](auto* o) { o->init_min_tri_angle_deg = -1; }},
      {"abs_pose_min_num_inliers", [](auto* o) { o->abs_pose_min_num_inliers = 3; }},
      {"abs_pose_max_error_px", [](auto* o) { o->abs_pose_max_error_px = 0; }},
      {"filter_max_reproj_error_px", [](auto* o) { o->filter_max_reproj_error_px = -2; }},
      {"filter_min_tri_angle_deg", [](auto* o) { o->filter_min_tri_angle_deg = -0.5; }},
      {"tri_max_error_px", [](auto* o) { o->tri_max_error_px = 0; }},
      {"global_ba_growth", [](auto* o) { o->global_ba_growth = 0; }},
      {"global_ba_min_interval", [](auto* o) { o->global_ba_min_interval = -1; }},
      {"intermediate_ba_max_iterations", [](auto* o) { o->intermediate_ba_max_iterations = 0; }},
      {"intermediate_ba_function_tolerance", [](auto* o) { o->intermediate_ba_function_tolerance = -1e-6; }},
      {"local_ba_function_tolerance", [](auto* o) { o->local_ba_function_tolerance = -1e-6; }},
      {"local_ba_num_images", [](auto* o) { o->local_ba_num_images = 0; }},
      {"max_reg_trials", [](auto* o) { o->max_reg_trials = 0; }},
      {"min_model_size", [](auto* o) { o->min_model_size = 1; }},
      {"init_max_num_trials", [](auto* o) { o->init_max_num_trials = 0; }},
      {"init_max_error_px", [](auto* o) { o->init_max_error_px = 0; }},
      {"local_ba_max_iterations", [](auto* o) { o->local_ba_max_iterations = 0; }},
      {"min_num_visible_to_try", [](auto* o) { o->min_num_visible_to_try = -1; }},
      {"next_view_policy", [](auto* o) { o->next_view_policy = "best_guess"; }},
  };
  for (const auto& [field, set] : cases) {
    IncrementalMapperOptions o;
    set(&o);
    try {
      o.Check();
      ADD_FAILURE() << field << ": accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("IncrementalMapperOptions." + field), std::string::npos) << e.what();
    }
  }
}

TEST(IncrementalMapperOptions, NaNThresholdsAreRejected) {
  IncrementalMapperOptions o;
  o.tri_max_error_px = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(o.Check(), InputError);
}

}  // namespace
}  // namespace psfm
