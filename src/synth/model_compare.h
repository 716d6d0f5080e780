// Comparison of a reconstruction with ground truth: images are matched by name, the estimate is
// aligned to the ground truth by a robust similarity on camera centres (RANSAC over Umeyama,
// geometry/similarity.h), and the accuracy figures used by the acceptance tests are reported.
#pragma once

#include <string>

#include "core/fields.h"
#include "geometry/ransac.h"
#include "geometry/rigid.h"
#include "scene/scene.h"

namespace psfm {

struct ModelCompareOptions {
  // Alignment inlier threshold on camera-centre distance, in GSD units (times gsd_m -> metres).
  double max_alignment_error_gsd = 30;
  int min_common_images = 3;         // fewer registered images in common -> success = false
  RansacOptions ransac;              // max_error is overwritten from max_alignment_error_gsd
  void Check() const;                // throws InputError naming the bad field
};

// The field list (core/fields.h): CLI flags, round-trip test.
PSFM_VISIT_FIELDS(ModelCompareOptions) {
  PSFM_FIELD(max_alignment_error_gsd);
  PSFM_FIELD(min_common_images);
  PSFM_FIELD(ransac);
}

struct ModelComparison {
  bool success = false;              // alignment found (errors below are meaningful)
  size_t num_ground_truth_images = 0;
  size_t num_registered = 0;         // registered estimate images whose name is in the ground truth
  size_t num_alignment_inliers = 0;  // images within the alignment threshold
  double registered_ratio = 0;       // num_registered / num_ground_truth_images
  Sim3d gt_from_estimate;            // the alignment applied to the estimate
  // Camera-centre errors over all num_registered images after alignment.
  double center_error_median_m = 0, center_error_rmse_m = 0, center_error_max_m = 0;
  double center_error_median_gsd = 0, center_error_rmse_gsd = 0;
  double rotation_error_median_deg = 0, rotation_error_max_deg = 0;
  double mean_reprojection_error_px = 0;  // of the estimate itself, over all its observations
  size_t num_points3D = 0;                // estimate
  size_t num_observations = 0;            // estimate
  double mean_track_length = 0;           // estimate
  double gsd_m = 0;                       // the GSD used for the GSD-relative figures
};

// Compares `estimate` to `ground_truth` (both unchanged). gsd_m > 0 is the ground sampling
// distance of the ground truth (metres per pixel), used for the threshold and GSD figures.
ModelComparison CompareToGroundTruth(const Reconstruction& estimate, const Reconstruction& ground_truth, double gsd_m,
                                     const ModelCompareOptions& options = {});

// The comparison as a JSON object (pretty-printed, keys as the field names above).
std::string ModelComparisonToJson(const ModelComparison& comparison);

}  // namespace psfm
