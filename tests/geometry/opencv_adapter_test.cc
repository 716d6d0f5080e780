#include "geometry/opencv_adapter.h"

#include <algorithm>
#include <cstdio>

#include <gtest/gtest.h>

#include "core/random.h"
#include "testing/geometry_synthetic.h"

namespace psfm {
namespace {

TEST(EstimateFundamentalUsac, InliersSatisfyEpipolarConstraint) {
  const auto s = testing::MakeSyntheticTwoView(1, 200, 0.3, 0.5);
  OpenCvRobustOptions options;
  options.max_error_px = 2.0;
  const auto F = EstimateFundamentalUsac(s.pixels1, s.pixels2, options);
  ASSERT_TRUE(F.has_value());
  EXPECT_EQ(F->inlier_mask.size(), 200u);
  size_t true_found = 0;
  for (size_t i = 0; i < 200; ++i) true_found += s.is_inlier[i] && F->inlier_mask[i];
  EXPECT_GE(true_found, 0.9 * 140);
  EXPECT_LE(F->num_inliers, 140u + 10u);
  // x2^T F x1 = 0: the true inliers lie on their epipolar lines within the 0.5 px noise, and F is
  // close to the true fundamental matrix (up to scale).
  const double mean_dist = testing::MeanEpipolarDistancePx(F->matrix, s);
  double max_dist = 0;
  for (size_t i = 0; i < 200; ++i)
    if (F->inlier_mask[i]) max_dist = std::max(max_dist, testing::EpipolarDistancePx(F->matrix, s.pixels1[i], s.pixels2[i]));
  std::printf("USAC F: mean epipolar distance %.3f px on true inliers, max %.3f px on its inliers\n", mean_dist, max_dist);
  // Measured: mean 0.54 px (the 0.5 px noise), max 1.63 px (inliers are within 2 px Sampson).
  EXPECT_LT(mean_dist, 1.0);
  EXPECT_LT(max_dist, 1.5 * options.max_error_px);
}

TEST(EstimateHomographyUsac, RecoversKnownHomography) {
  Eigen::Matrix3d H;
  H << 1.1, 0.02, 30, -0.01, 0.95, -12, 1e-5, 2e-5, 1;
  Rng rng = MakeRng(2);
  std::uniform_real_distribution<double> uni(0, 1000);
  std::vector<Eigen::Vector2d> p1, p2;
  for (int i = 0; i < 100; ++i) {
    p1.emplace_back(uni(rng), uni(rng));
    p2.push_back(i < 30 ? Eigen::Vector2d(uni(rng), uni(rng)) : Eigen::Vector2d((H * p1.back().homogeneous()).hnormalized()));
  }
  OpenCvRobustOptions options;
  options.max_error_px = 1.0;
  const auto result = EstimateHomographyUsac(p1, p2, options);
  ASSERT_TRUE(result.has_value());
  EXPECT_GE(result->num_inliers, 70u);
  EXPECT_LE(result->num_inliers, 72u);
  const Eigen::Matrix3d Hn = result->matrix / result->matrix(2, 2);
  for (int i = 30; i < 100; ++i) EXPECT_LT(((Hn * p1[i].homogeneous()).hnormalized() - p2[i]).norm(), 1e-3);  // OpenCV refines to ~1e-5 px
}

TEST(EstimateUsac, TooFewPointsGiveNullopt) {
  const std::vector<Eigen::Vector2d> three = {{0, 0}, {1, 0}, {0, 1}};
  EXPECT_FALSE(EstimateHomographyUsac(three, three, OpenCvRobustOptions{}).has_value());
  EXPECT_FALSE(EstimateFundamentalUsac(three, three, OpenCvRobustOptions{}).has_value());
}

}  // namespace
}  // namespace psfm
