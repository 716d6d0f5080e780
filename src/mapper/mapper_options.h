// Options and statistics of the incremental mapper (paper section III-A). The stage files
// (initial_pair, registration, triangulator, point_filter, mapper_state) read their thresholds
// from here, so none of them includes the driver's header.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "ba/bundle_adjustment.h"
#include "core/fields.h"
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
  // Global BA each time the model grows by this fraction. 0.2 since session 14 (COLMAP and psfm
  // before: 0.1): on the 990-image nadir and 780-image oblique blocks the jobs' CPU fell from 214 /
  // 204 s to 177 / 154 s with the same registered images and centre RMSE (0.387 / 0.150 GSD), and
  // the five real sets self-calibrate to the same intrinsics and reprojection errors (README).
  double global_ba_growth = 0.2;
  int global_ba_min_interval = 0;     // ... and by at least this many images (0: no minimum)
  // BA schedule (issue 18, docs/mapper.md "BA schedule"): the global BAs while a model grows
  // ("intermediate") and the local BAs stop once an LM step changes the cost by less than these
  // fractions; the model's last two global BAs (and the initial pair's) use ba.* in full. The
  // model the local BAs hand over is already within ~1e-4 of a global optimum, and what a
  // tighter stop adds there is re-done by the next BA: on the synthetic 156- and 399-image
  // blocks (and the 156 one self-calibrating, and fountain-P11) 1e-4 gives the same registered
  // images, centre RMSE and reprojection error as 1e-6 (within 0.1%) with 0.26-0.4x (global)
  // and 0.43x (local) the iterations, 0.5-0.6x the mapper CPU. Before session 10 (and to
  // reproduce it): both tolerances = ba.function_tolerance (1e-6), and
  // intermediate_ba_max_iterations = ba.max_iterations (50, the default).
  int intermediate_ba_max_iterations = 50;
  // The model's last two global BAs (after the last registration) with ba.* in full (true), or
  // stopped like the intermediate ones (false): the parallel pipeline's jobs, whose models the
  // merge's final BA converges again (PipelineOptions::full_job_end_ba, session 18).
  bool full_end_ba = true;
  double intermediate_ba_function_tolerance = 1e-4;
  double local_ba_function_tolerance = 1e-4;
  // Images in the local BA window: the new image and the registered images sharing most points
  // with it (COLMAP, and psfm until session 17: 6). 3 since session 18: two `psfm reconstruct
  // --threads 1` runs at once (6 against 3) gave jobs CPU 172.6 -> 118.7 s on the 990-image nadir
  // block (centre RMSE 0.3886 -> 0.3883 GSD) and 131.3 -> 98.0 s on the 780-image oblique block
  // (0.1501 -> 0.1505 GSD), the same registered images; boruszyn_kap (28 real images,
  // self-calibrating): the same images, reprojection error 0.9607 -> 0.9601 px. The local BAs get
  // 2x cheaper (fewer variable poses and points), the global BAs do ~7% more iterations.
  int local_ba_num_images = 3;
  // A local BA after every registration (COLMAP's schedule). false: none; the new image's window
  // is still completed, merged and filtered, and the global BAs at global_ba_growth refine the
  // model. The parallel pipeline's cluster jobs run without (PipelineOptions::job_local_ba,
  // session 20): their models have at most --cluster-size images, so at most a sixth of a model's
  // images (20% growth) wait for the next global BA, and the merge's final BA converges the merged
  // model.
  bool local_ba = true;
  int max_reg_trials = 2;             // re-tries of an image that failed to register
  bool multiple_models = true;        // continue with remaining images after a model ends
  int min_model_size = 3;             // smaller models are discarded (and reported)
  int init_max_num_trials = 30;       // initial pair: candidates tried before giving up
  double init_max_error_px = 4;       // initial pair: relative-pose RANSAC threshold, pixels
  int local_ba_max_iterations = 25;   // Ceres iterations of a local BA (ba.max_iterations: global)
  int min_num_visible_to_try = 0;     // next-best view: candidates need this many visible points
                                      // (0: abs_pose_min_num_inliers)
  std::string next_view_policy = "visible_x_spread";  // next-best-view ranking (next_view_policy.h)
  BundleAdjustmentOptions ba;         // ba.refine_intrinsics is ignored: see self_calibration
  SelfCalibrationOptions self_calibration;  // intrinsics refined in global BAs (off: fixed)
  void Check() const;                 // throws InputError naming the bad field
};

// The field list (core/fields.h): job-spec JSON, reuse key, round-trip test.
PSFM_VISIT_FIELDS(IncrementalMapperOptions) {
  PSFM_FIELD(seed);
  PSFM_FIELD(num_threads);
  PSFM_FIELD(min_num_matches);
  PSFM_FIELD(init_min_num_inliers);
  PSFM_FIELD(init_min_tri_angle_deg);
  PSFM_FIELD(abs_pose_min_num_inliers);
  PSFM_FIELD(abs_pose_max_error_px);
  PSFM_FIELD(filter_max_reproj_error_px);
  PSFM_FIELD(filter_min_tri_angle_deg);
  PSFM_FIELD(tri_max_error_px);
  PSFM_FIELD(global_ba_growth);
  PSFM_FIELD(global_ba_min_interval);
  PSFM_FIELD(intermediate_ba_max_iterations);
  PSFM_FIELD(full_end_ba);
  PSFM_FIELD(intermediate_ba_function_tolerance);
  PSFM_FIELD(local_ba_function_tolerance);
  PSFM_FIELD(local_ba_num_images);
  PSFM_FIELD(local_ba);
  PSFM_FIELD(max_reg_trials);
  PSFM_FIELD(multiple_models);
  PSFM_FIELD(min_model_size);
  PSFM_FIELD(init_max_num_trials);
  PSFM_FIELD(init_max_error_px);
  PSFM_FIELD(local_ba_max_iterations);
  PSFM_FIELD(min_num_visible_to_try);
  PSFM_FIELD(next_view_policy);
  PSFM_FIELD(ba);
  PSFM_FIELD(self_calibration);
}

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

// The field list (core/fields.h): job-spec JSON, reuse key, round-trip test.
PSFM_VISIT_FIELDS(MapperStats) {
  PSFM_FIELD(time_registration_s);
  PSFM_FIELD(time_triangulation_s);
  PSFM_FIELD(time_local_ba_s);
  PSFM_FIELD(time_global_ba_s);
  PSFM_FIELD(time_total_s);
  PSFM_FIELD(num_local_ba);
  PSFM_FIELD(num_global_ba);
  PSFM_FIELD(num_local_ba_iterations);
  PSFM_FIELD(num_global_ba_iterations);
  PSFM_FIELD(num_registration_failures);
  PSFM_FIELD(num_initial_pair_trials);
  PSFM_FIELD(num_points_merged);
  PSFM_FIELD(num_points_filtered);
}

// Its keys in stats.json of psfm map (which adds time_s/load and the per-model figures).
PSFM_REPORT_FIELDS(MapperStats) {
  PSFM_KEY(time_registration_s, "time_s/registration");
  PSFM_KEY(time_triangulation_s, "time_s/triangulation");
  PSFM_KEY(time_local_ba_s, "time_s/local_ba");
  PSFM_KEY(time_global_ba_s, "time_s/global_ba");
  PSFM_KEY(time_total_s, "time_s/mapper_total");
  PSFM_KEY(num_local_ba, "num_local_ba");
  PSFM_KEY(num_global_ba, "num_global_ba");
  PSFM_KEY(num_local_ba_iterations, "num_local_ba_iterations");
  PSFM_KEY(num_global_ba_iterations, "num_global_ba_iterations");
  PSFM_KEY(num_registration_failures, "num_registration_failures");
  PSFM_KEY(num_initial_pair_trials, "num_initial_pair_trials");
  PSFM_KEY(num_points_merged, "num_points_merged");
  PSFM_KEY(num_points_filtered, "num_observations_filtered");
}

}  // namespace psfm
