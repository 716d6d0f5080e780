#include "geometry/relative_pose.h"

#include <algorithm>
#include <cstdio>

#include <gtest/gtest.h>

#include "testing/geometry_synthetic.h"

namespace psfm {
namespace {

using testing::DirectionErrorDeg;
using testing::MakeSyntheticTwoView;
using testing::RotationErrorDeg;

RansacOptions AngularOptions(double max_error_px, double focal_px, uint64_t seed) {
  RansacOptions o;
  o.max_error = max_error_px / focal_px;
  o.seed = seed;
  return o;
}

TEST(EstimateRelativePose, ExactDataRecoversPose) {
  const auto s = MakeSyntheticTwoView(1, 50, 0.0, 0.0);
  const auto report = EstimateRelativePose(s.bearings1, s.bearings2, AngularOptions(1.0, 3000, 1));
  ASSERT_TRUE(report.success);
  EXPECT_EQ(report.num_inliers, 50u);
  EXPECT_LT(RotationErrorDeg(report.cam2_from_cam1.rotation, s.cam2_from_cam1.rotation), 1e-6);
  EXPECT_LT(DirectionErrorDeg(report.cam2_from_cam1.translation, s.cam2_from_cam1.translation), 1e-5);
  EXPECT_NEAR(report.cam2_from_cam1.translation.norm(), 1.0, 1e-12);
}

// The convention check: x_cam2 = R x_cam1 + t (not OpenGV's pose of cam2 in cam1).
TEST(EstimateRelativePose, ReturnsCam2FromCam1) {
  const auto s = MakeSyntheticTwoView(2, 30, 0.0, 0.0);
  const auto report = EstimateRelativePose(s.bearings1, s.bearings2, AngularOptions(1.0, 3000, 2));
  ASSERT_TRUE(report.success);
  const double scale = s.cam2_from_cam1.translation.norm();
  for (size_t i = 0; i < s.points.size(); ++i) {
    const Eigen::Vector3d in_cam2 = report.cam2_from_cam1.rotation * s.points[i] +
                                    scale * report.cam2_from_cam1.translation;
    EXPECT_LT(DirectionErrorDeg(in_cam2, s.bearings2[i]), 1e-5);
  }
}

// Bounds: 3x the worst of the three seeds as measured (README "Measured figures"): rotation
// 0.0088 / 0.0242 deg and translation direction 0.040 / 0.161 deg at 30% / 50% outliers.
constexpr double kRelRotBoundDeg30 = 0.026, kRelRotBoundDeg50 = 0.072;
constexpr double kRelDirBoundDeg30 = 0.12, kRelDirBoundDeg50 = 0.48;

class RelativePoseNoisy : public ::testing::TestWithParam<double> {};

TEST_P(RelativePoseNoisy, AccurateWithNoiseAndOutliers) {
  const double outlier_ratio = GetParam();
  double worst_rot = 0, worst_dir = 0;
  for (uint64_t seed = 10; seed < 13; ++seed) {
    const auto s = MakeSyntheticTwoView(seed, 400, outlier_ratio, 0.5);
    const auto report = EstimateRelativePose(s.bearings1, s.bearings2, AngularOptions(2.0, 3000, seed));
    ASSERT_TRUE(report.success) << seed;
    const double rot_err = RotationErrorDeg(report.cam2_from_cam1.rotation, s.cam2_from_cam1.rotation);
    const double dir_err = DirectionErrorDeg(report.cam2_from_cam1.translation, s.cam2_from_cam1.translation);
    worst_rot = std::max(worst_rot, rot_err);
    worst_dir = std::max(worst_dir, dir_err);
    EXPECT_LT(rot_err, outlier_ratio < 0.4 ? kRelRotBoundDeg30 : kRelRotBoundDeg50) << seed;
    EXPECT_LT(dir_err, outlier_ratio < 0.4 ? kRelDirBoundDeg30 : kRelDirBoundDeg50) << seed;
    size_t true_inliers_found = 0, num_true = 0;
    for (size_t i = 0; i < s.is_inlier.size(); ++i) {
      num_true += s.is_inlier[i];
      true_inliers_found += s.is_inlier[i] && report.inlier_mask[i];
    }
    EXPECT_GE(true_inliers_found, 0.95 * num_true) << seed;
    // Random outliers near their epipolar line are accepted; at most a few percent.
    EXPECT_LE(report.num_inliers, num_true + 0.1 * (s.is_inlier.size() - num_true)) << seed;
  }
  std::printf("relative pose, %.0f%% outliers: worst rotation %.4f deg, translation direction %.4f deg\n",
              100 * outlier_ratio, worst_rot, worst_dir);
}

INSTANTIATE_TEST_SUITE_P(OutlierRatios, RelativePoseNoisy, ::testing::Values(0.3, 0.5));

TEST(EstimateRelativePose, DeterministicForSeed) {
  const auto s = MakeSyntheticTwoView(21, 300, 0.4, 0.5);
  const auto a = EstimateRelativePose(s.bearings1, s.bearings2, AngularOptions(2.0, 3000, 7));
  const auto b = EstimateRelativePose(s.bearings1, s.bearings2, AngularOptions(2.0, 3000, 7));
  ASSERT_TRUE(a.success);
  EXPECT_EQ(a.inlier_mask, b.inlier_mask);
  EXPECT_EQ(a.num_iterations, b.num_iterations);
  EXPECT_EQ(a.cam2_from_cam1.rotation.coeffs(), b.cam2_from_cam1.rotation.coeffs());
  EXPECT_EQ(a.cam2_from_cam1.translation, b.cam2_from_cam1.translation);
}

TEST(EstimateRelativePose, TooFewPointsFail) {
  const auto s = MakeSyntheticTwoView(3, 4, 0.0, 0.0);
  const auto report = EstimateRelativePose(s.bearings1, s.bearings2, AngularOptions(1.0, 3000, 0));
  EXPECT_FALSE(report.success);
  EXPECT_EQ(report.inlier_mask.size(), 4u);
  EXPECT_EQ(report.num_inliers, 0u);
}

TEST(EstimateRelativePose, AllOutliersFail) {
  // Independent random bearings: no pose explains more than a handful of them.
  const auto s = MakeSyntheticTwoView(4, 200, 1.0, 0.0);
  RansacOptions options = AngularOptions(0.5, 3000, 4);
  options.max_iterations = 500;
  options.min_num_inliers = 15;
  const auto report = EstimateRelativePose(s.bearings1, s.bearings2, options);
  EXPECT_FALSE(report.success);
  EXPECT_EQ(report.num_inliers, 0u);
}

TEST(EstimateRelativePose, SizeMismatchThrows) {
  const std::vector<Eigen::Vector3d> a(6, Eigen::Vector3d::UnitZ()), b(5, Eigen::Vector3d::UnitZ());
  EXPECT_THROW(EstimateRelativePose(a, b, RansacOptions{}), InputError);
}

}  // namespace
}  // namespace psfm
