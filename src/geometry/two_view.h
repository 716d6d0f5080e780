// Two-view geometric verification of putative matches (features layer calls this).
// Known intrinsics: essential matrix (through the relative-pose kernel); fallback for
// uncalibrated or planar scenes: fundamental matrix and homography (OpenCV adapter).
#pragma once

#include <vector>

#include <Eigen/Core>

#include "core/fields.h"
#include "geometry/camera.h"
#include "geometry/ransac.h"
#include "geometry/rigid.h"

namespace psfm {

// Same codes as COLMAP's TwoViewGeometry::ConfigurationType (stored in the database).
enum class TwoViewConfig : int {
  kUndefined = 0, kDegenerate = 1, kCalibrated = 2, kUncalibrated = 3, kPlanar = 4,
  kPanoramic = 5, kPlanarOrPanoramic = 6, kWatermark = 7, kMultiple = 8
};

struct TwoViewOptions {
  double max_error_px = 4.0;       // inlier threshold, pixels
  int min_num_inliers = 15;        // fewer verified inliers -> kDegenerate
  double confidence = 0.9999;
  int max_iterations = 10000;
  bool use_known_intrinsics = true;  // essential first; fundamental if it fails
  uint64_t seed = 0;
  // The essential matrix is trusted (kCalibrated) only if its inliers are at least this
  // fraction of the fundamental matrix's (else the intrinsics are wrong: kUncalibrated).
  double min_e_f_inlier_ratio = 0.95;
  // H inliers / E-or-F inliers above this -> planar or panoramic (kPlanarOrPanoramic), as COLMAP.
  double max_h_inlier_ratio = 0.8;

  // Throws InputError naming the bad field.
  void Check() const;
};

// The field list (core/fields.h): the CLI flags (tools/field_flags.h), round-trip test.
PSFM_VISIT_FIELDS(TwoViewOptions) {
  PSFM_FIELD(max_error_px);
  PSFM_FIELD(min_num_inliers);
  PSFM_FIELD(confidence);
  PSFM_FIELD(max_iterations);
  PSFM_FIELD(use_known_intrinsics);
  PSFM_FIELD(seed);
  PSFM_FIELD(min_e_f_inlier_ratio);
  PSFM_FIELD(max_h_inlier_ratio);
}

struct TwoViewGeometry {
  TwoViewConfig config = TwoViewConfig::kUndefined;
  std::vector<int> inliers;        // indices into the input match list
  Eigen::Matrix3d E = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d F = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  Rigid3d cam2_from_cam1;          // valid for kCalibrated, and for kPlanarOrPanoramic when E != 0
};

// points1[i] <-> points2[i] are pixel positions of matched keypoints (distorted, as detected).
// F and H are estimated on undistorted pixels K * ImageToNormalized(pixel) of each camera, so
// they are exact for the pinhole part of the camera model. Decision (COLMAP's logic):
//   E (known intrinsics) with >= min inliers and >= min_e_f_inlier_ratio of F's -> kCalibrated;
//   else F with >= min inliers -> kUncalibrated; else H alone -> kPlanar; else kDegenerate;
//   and kPlanarOrPanoramic instead of kCalibrated/kUncalibrated when H explains more than
//   max_h_inlier_ratio of the E/F inliers. `inliers` are those of the chosen E, F or H.
// Undistorted pixel of the pinhole part of each point: K * ImageToNormalized(pixel), the
// coordinates F and H of VerifyTwoView refer to.
std::vector<Eigen::Vector2d> UndistortedPixels(const Camera& camera, const std::vector<Eigen::Vector2d>& pixels);

// The fundamental matrix on undistorted pixels (x2^T F x1 = 0) of a calibrated geometry's E:
// K2^-T E K1^-1 with the pinhole parts of the cameras.
Eigen::Matrix3d FundamentalFromEssential(const Camera& camera1, const Camera& camera2, const Eigen::Matrix3d& E);

TwoViewGeometry VerifyTwoView(const Camera& camera1, const Camera& camera2,
                              const std::vector<Eigen::Vector2d>& points1,
                              const std::vector<Eigen::Vector2d>& points2, const TwoViewOptions& options);

}  // namespace psfm
