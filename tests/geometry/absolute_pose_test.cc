#include "geometry/absolute_pose.h"

#include <algorithm>
#include <cstdio>

#include <gtest/gtest.h>

#include "core/check.h"
#include "testing/geometry_synthetic.h"

namespace psfm {
namespace {

using testing::MakeSyntheticAbsolute;
using testing::RotationErrorDeg;

RansacOptions AngularOptions(double max_error_px, uint64_t seed) {
  RansacOptions o;
  o.max_error = max_error_px / 3000.0;
  o.seed = seed;
  return o;
}

TEST(EstimateAbsolutePose, ExactDataRecoversPose) {
  const auto s = MakeSyntheticAbsolute(1, 40, 0.0, 0.0);
  const auto report = EstimateAbsolutePose(s.bearings, s.points_world, AngularOptions(1.0, 1));
  ASSERT_TRUE(report.success);
  EXPECT_EQ(report.num_inliers, 40u);
  EXPECT_LT(RotationErrorDeg(report.cam_from_world.rotation, s.cam_from_world.rotation), 1e-6);
  EXPECT_LT((ProjectionCenter(report.cam_from_world) - ProjectionCenter(s.cam_from_world)).norm(), 1e-6);
}

// Measured worst of three seeds: rotation 0.0065 / 0.0074 deg, centre 1.22 / 1.22 mm at 30% / 50%.
constexpr double kAbsRotBoundDeg = 0.022, kAbsCenterBoundM = 0.0036;

class AbsolutePoseNoisy : public ::testing::TestWithParam<double> {};

// Bounds: 3x the worst of the three seeds as measured (README "Measured figures").
TEST_P(AbsolutePoseNoisy, AccurateWithNoiseAndOutliers) {
  double worst_rot = 0, worst_center = 0;
  for (uint64_t seed = 20; seed < 23; ++seed) {
    const auto s = MakeSyntheticAbsolute(seed, 300, GetParam(), 0.5);
    const auto report = EstimateAbsolutePose(s.bearings, s.points_world, AngularOptions(2.0, seed));
    ASSERT_TRUE(report.success) << seed;
    const double rot = RotationErrorDeg(report.cam_from_world.rotation, s.cam_from_world.rotation);
    // Points 8-12 m away with 0.5 px noise at f = 3000 px: the centre is good to a few mm.
    const double center = (ProjectionCenter(report.cam_from_world) - ProjectionCenter(s.cam_from_world)).norm();
    worst_rot = std::max(worst_rot, rot);
    worst_center = std::max(worst_center, center);
    EXPECT_LT(rot, kAbsRotBoundDeg) << seed;
    EXPECT_LT(center, kAbsCenterBoundM) << seed;
    size_t agree = 0;
    for (size_t i = 0; i < s.is_inlier.size(); ++i) agree += (s.is_inlier[i] != 0) == (report.inlier_mask[i] != 0);
    EXPECT_GE(agree, s.is_inlier.size() - 3) << seed;  // only 2-sigma-plus noise tails disagree
  }
  std::printf("absolute pose, %.0f%% outliers: worst rotation %.4f deg, centre %.2f mm\n", 100 * GetParam(), worst_rot,
              1000 * worst_center);
}

INSTANTIATE_TEST_SUITE_P(OutlierRatios, AbsolutePoseNoisy, ::testing::Values(0.3, 0.5));

TEST(EstimateAbsolutePose, DeterministicForSeed) {
  const auto s = MakeSyntheticAbsolute(5, 200, 0.4, 0.5);
  const auto a = EstimateAbsolutePose(s.bearings, s.points_world, AngularOptions(2.0, 9));
  const auto b = EstimateAbsolutePose(s.bearings, s.points_world, AngularOptions(2.0, 9));
  ASSERT_TRUE(a.success);
  EXPECT_EQ(a.inlier_mask, b.inlier_mask);
  EXPECT_EQ(a.cam_from_world.translation, b.cam_from_world.translation);
}

TEST(EstimateAbsolutePose, TooFewPointsFail) {
  const auto s = MakeSyntheticAbsolute(6, 3, 0.0, 0.0);
  const auto report = EstimateAbsolutePose(s.bearings, s.points_world, AngularOptions(1.0, 0));
  EXPECT_FALSE(report.success);
  EXPECT_EQ(report.inlier_mask.size(), 3u);
}

TEST(EstimateAbsolutePose, AllOutliersFail) {
  const auto s = MakeSyntheticAbsolute(7, 200, 1.0, 0.0);
  RansacOptions options = AngularOptions(1.0, 7);
  options.max_iterations = 1000;
  options.min_num_inliers = 10;
  const auto report = EstimateAbsolutePose(s.bearings, s.points_world, options);
  EXPECT_FALSE(report.success);
}

TEST(EstimateAbsolutePose, CollinearPointsFail) {
  // Points on one line leave the rotation about the line undetermined.
  const Rigid3d cam_from_world;
  std::vector<Eigen::Vector3d> points, bearings;
  for (int i = 0; i < 20; ++i) {
    points.emplace_back(-1.0 + 0.1 * i, 0.5 - 0.05 * i, 10.0 + 0.2 * i);
    bearings.push_back((cam_from_world * points.back()).normalized());
  }
  const auto report = EstimateAbsolutePose(bearings, points, AngularOptions(1.0, 0));
  EXPECT_FALSE(report.success);
}

TEST(RefineAbsolutePose, ConvergesFromPerturbedPose) {
  const auto s = MakeSyntheticAbsolute(8, 100, 0.0, 0.5);
  Rigid3d start = s.cam_from_world;
  start.rotation = (start.rotation * Eigen::Quaterniond(Eigen::AngleAxisd(0.02, Eigen::Vector3d::UnitX()))).normalized();
  start.translation += Eigen::Vector3d(0.3, -0.2, 0.1);
  const Rigid3d refined = RefineAbsolutePose(start, s.bearings, s.points_world, 2.0 / 3000);
  EXPECT_LT(RotationErrorDeg(refined.rotation, s.cam_from_world.rotation), 0.05);
  EXPECT_LT((ProjectionCenter(refined) - ProjectionCenter(s.cam_from_world)).norm(), 0.02);
}

TEST(RefineAbsolutePose, BadInputThrows) {
  const std::vector<Eigen::Vector3d> a(4, Eigen::Vector3d::UnitZ()), b(3, Eigen::Vector3d::UnitZ());
  EXPECT_THROW(RefineAbsolutePose(Rigid3d{}, a, b, 0.001), InputError);
  EXPECT_THROW(RefineAbsolutePose(Rigid3d{}, a, a, 0.0), InputError);
}

}  // namespace
}  // namespace psfm
