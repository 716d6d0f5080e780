// Options and statistics of the incremental mapper (paper section III-A). The stage files
// (initial_pair, registration, triangulator, point_filter, mapper_state) read their thresholds
// from here, so none of them includes the driver's header.
#pragma once

#include <cstddef>
#include <cstdint>

#include "ba/bundle_adjustment.h"
#include "mapper/self_calibration.h"

namespace psfm {

struct IncrementalMapperOptions {
  uint64_t seed = 0;                  // all RANSAC streams derive from it
  int num_threads = 1;                // threads inside one mapper job (BA); <= 0: all cores
  int min_num_matches = 15;           // pairs with fewer verified matches are ignored
  int init_min_num_inliers = 100;     // initial pair: minimum inliers of the relative pose
  double init_min_tri_angle_deg = 4;  // initial pair: minimum median triangulation angle
  int abs_pose_min_num_inliers = 30;  // registration: minimum inliers
  double abs_pose_max_error_px = 8;   // registration: RANSAC threshold
  double filter_max_reproj_error_px = 4;  // observations above are removed
  double filter_min_tri_angle_deg = 1.5;  // points below are removed
  double tri_max_error_px = 4;           // triangulation / continuation threshold
  double global_ba_growth = 0.1;      // global BA each time the model grows by this fraction
  int local_ba_num_images = 6;        // images in the local BA window
  int max_reg_trials = 2;             // re-tries of an image that failed to register
  bool multiple_models = true;        // continue with remaining images after a model ends
  int min_model_size = 3;             // smaller models are discarded (and reported)
  int init_max_num_trials = 30;       // initial pair: candidates tried before giving up
  double init_max_error_px = 4;       // initial pair: relative-pose RANSAC threshold, pixels
  int local_ba_max_iterations = 25;   // Ceres iterations of a local BA (ba.max_iterations: global)
  int min_num_visible_to_try = 0;     // next-best view: candidates need this many visible points
                                      // (0: abs_pose_min_num_inliers)
  BundleAdjustmentOptions ba;         // ba.refine_intrinsics is ignored: see self_calibration
  SelfCalibrationOptions self_calibration;  // intrinsics refined in global BAs (off: fixed)
  void Check() const;                 // throws InputError naming the bad field
};

struct MapperStats {
  double time_registration_s = 0;
  double time_triangulation_s = 0;
  double time_local_ba_s = 0;
  double time_global_ba_s = 0;
  double time_total_s = 0;
  int num_local_ba = 0;
  int num_global_ba = 0;
  int num_local_ba_iterations = 0;    // Ceres iterations summed over the local BAs
  int num_global_ba_iterations = 0;   // ... over the global BAs
  int num_registration_failures = 0;  // absolute-pose attempts that failed
  int num_initial_pair_trials = 0;    // initial pairs tried (over all models)
  size_t num_points_merged = 0;       // merges of 3D points found to be one track
  size_t num_points_filtered = 0;     // observations removed by the filters
};

}  // namespace psfm
