// The one adapter to OpenCV's calib3d robust estimators (USAC, Barath et al.), on our types.
// Deterministic: single-threaded, the sampler seeded from our options.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "core/fields.h"

namespace psfm {

struct OpenCvRobustOptions {
  double max_error_px = 4.0;    // inlier threshold, pixels (Sampson distance for F, transfer for H)
  double confidence = 0.9999;   // RANSAC confidence
  int max_iterations = 10000;
  uint64_t seed = 0;            // sampler seed (folded to 32 bits for OpenCV)
};

// The field list (core/fields.h): round-trip test.
PSFM_VISIT_FIELDS(OpenCvRobustOptions) {
  PSFM_FIELD(max_error_px);
  PSFM_FIELD(confidence);
  PSFM_FIELD(max_iterations);
  PSFM_FIELD(seed);
}

struct RobustMatrixResult {
  Eigen::Matrix3d matrix = Eigen::Matrix3d::Zero();
  std::vector<char> inlier_mask;  // one entry per correspondence
  size_t num_inliers = 0;
};

// Fundamental matrix x2^T F x1 = 0 by USAC (>= 8 correspondences), or nullopt if OpenCV
// finds none.
std::optional<RobustMatrixResult> EstimateFundamentalUsac(const std::vector<Eigen::Vector2d>& points1,
                                                          const std::vector<Eigen::Vector2d>& points2,
                                                          const OpenCvRobustOptions& options);

// Homography x2 ~ H x1 by USAC (>= 4 correspondences), or nullopt if OpenCV finds none.
std::optional<RobustMatrixResult> EstimateHomographyUsac(const std::vector<Eigen::Vector2d>& points1,
                                                         const std::vector<Eigen::Vector2d>& points2,
                                                         const OpenCvRobustOptions& options);

}  // namespace psfm
