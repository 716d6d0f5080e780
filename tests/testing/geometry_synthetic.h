// Synthetic correspondences with ground truth for the geometry kernel tests: a UAV-like view
// pair / camera observing points 8-12 m ahead, Gaussian pixel noise and uniformly random
// outliers. Deterministic for a seed.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "geometry/camera.h"
#include "geometry/rigid.h"

namespace psfm::testing {

// 4000 x 3000 px, f = 3000 px, principal point at the centre, no distortion.
Camera GeometryTestCamera();

// Rotation angle in degrees between two rotations.
double RotationErrorDeg(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b);
// Angle in degrees between two (non-zero) directions.
double DirectionErrorDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b);

// Symmetric point-to-epipolar-line distance (pixels, mean of both images) of x2^T F x1 = 0.
double EpipolarDistancePx(const Eigen::Matrix3d& F, const Eigen::Vector2d& x1, const Eigen::Vector2d& x2);
// Mean EpipolarDistancePx over the true inliers of the two-view scene (pixels; no distortion).
struct SyntheticTwoView;
double MeanEpipolarDistancePx(const Eigen::Matrix3d& F, const SyntheticTwoView& s);
// The true fundamental matrix of the scene, K^-T [t]x R K^-1 (scaled to unit Frobenius norm).
Eigen::Matrix3d TrueFundamental(const SyntheticTwoView& s);
// Distance between two matrices up to scale and sign: min |A/|A| -+ B/|B||.
double ProjectiveDistance(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b);

struct SyntheticTwoView {
  Camera camera;                          // both views
  Rigid3d cam2_from_cam1;                 // ground truth, |t| = baseline
  std::vector<Eigen::Vector3d> points;    // in cam1 frame (inliers; outliers keep the true point)
  std::vector<Eigen::Vector2d> pixels1, pixels2;
  std::vector<Eigen::Vector3d> bearings1, bearings2;  // from the noisy pixels
  std::vector<char> is_inlier;
};

// `num_points` correspondences, the last round(outlier_ratio * n) of which (shuffled) have a
// random pixel in view 2. baseline_m is |t|, the relative rotation ~5 deg about a random axis.
SyntheticTwoView MakeSyntheticTwoView(uint64_t seed, int num_points, double outlier_ratio, double noise_px,
                                      double baseline_m = 1.5);

struct SyntheticAbsolute {
  Camera camera;
  Rigid3d cam_from_world;                 // ground truth
  std::vector<Eigen::Vector3d> points_world;
  std::vector<Eigen::Vector2d> pixels;
  std::vector<Eigen::Vector3d> bearings;  // from the noisy pixels
  std::vector<char> is_inlier;
};

SyntheticAbsolute MakeSyntheticAbsolute(uint64_t seed, int num_points, double outlier_ratio, double noise_px);

}  // namespace psfm::testing
