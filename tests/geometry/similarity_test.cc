#include "geometry/similarity.h"

#include <cstdio>

#include <gtest/gtest.h>

#include "core/check.h"
#include "core/random.h"

namespace psfm {
namespace {

Sim3d TrueSim() {
  Sim3d s;
  s.scale = 2.5;
  s.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, -2, 0.5).normalized()));
  s.translation = Eigen::Vector3d(10, -4, 3);
  return s;
}

double RotationErrorDeg(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return a.angularDistance(b) * 180.0 / M_PI;
}

TEST(EstimateSim3d, ExactRecovery) {
  const Sim3d truth = TrueSim();
  Rng rng = MakeRng(1);
  std::uniform_real_distribution<double> uni(-20, 20);
  std::vector<Eigen::Vector3d> src, dst;
  for (int i = 0; i < 10; ++i) {
    src.emplace_back(uni(rng), uni(rng), uni(rng));
    dst.push_back(truth * src.back());
  }
  const auto sim = EstimateSim3d(src, dst);
  ASSERT_TRUE(sim.has_value());
  EXPECT_NEAR(sim->scale, truth.scale, 1e-12);
  EXPECT_LT(RotationErrorDeg(sim->rotation, truth.rotation), 1e-9);
  EXPECT_LT((sim->translation - truth.translation).norm(), 1e-9);
  // Inverse maps dst back to src.
  EXPECT_LT((sim->Inverse() * dst[3] - src[3]).norm(), 1e-9);
}

TEST(EstimateSim3d, ThreePointsSuffice) {
  const Sim3d truth = TrueSim();
  const std::vector<Eigen::Vector3d> src = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  std::vector<Eigen::Vector3d> dst;
  for (const auto& p : src) dst.push_back(truth * p);
  const auto sim = EstimateSim3d(src, dst);
  ASSERT_TRUE(sim.has_value());
  EXPECT_NEAR(sim->scale, truth.scale, 1e-12);
  EXPECT_LT((sim->translation - truth.translation).norm(), 1e-9);
}

TEST(EstimateSim3d, DegenerateInputFails) {
  const std::vector<Eigen::Vector3d> collinear = {{0, 0, 0}, {1, 1, 1}, {2, 2, 2}, {5, 5, 5}};
  const std::vector<Eigen::Vector3d> other = {{0, 0, 1}, {1, 0, 0}, {0, 1, 0}, {3, 1, 0}};
  EXPECT_FALSE(EstimateSim3d(collinear, other).has_value());
  EXPECT_FALSE(EstimateSim3d(other, collinear).has_value());
  const std::vector<Eigen::Vector3d> coincident(4, Eigen::Vector3d(1, 2, 3));
  EXPECT_FALSE(EstimateSim3d(coincident, coincident).has_value());
  EXPECT_FALSE(EstimateSim3d(other, {other[0], other[1], other[2]}).has_value());  // size mismatch
  EXPECT_FALSE(EstimateSim3d({other[0], other[1]}, {other[0], other[1]}).has_value());
}

TEST(PointDistanceResidual, SquaredDistance) {
  const std::vector<Eigen::Vector3d> src = {{1, 0, 0}}, dst = {{3, 4, 0}};
  const auto residual = PointDistanceResidual(src, dst);
  Sim3d identity;
  EXPECT_DOUBLE_EQ(residual(identity, 0), 4.0 + 16.0);
  Sim3d s;
  s.scale = 3;
  s.translation = Eigen::Vector3d(0, 4, 0);
  EXPECT_DOUBLE_EQ(residual(s, 0), 0.0);
}

class Sim3dRansacOutliers : public ::testing::TestWithParam<double> {};

TEST_P(Sim3dRansacOutliers, ScaleWithinTolerance) {
  const Sim3d truth = TrueSim();
  Rng rng = MakeRng(7);
  std::uniform_real_distribution<double> uni(-100, 100);
  std::normal_distribution<double> noise(0, 0.05);
  std::vector<Eigen::Vector3d> src, dst;
  std::vector<char> is_inlier;
  const int n = 300;
  const int num_outliers = static_cast<int>(GetParam() * n);
  for (int i = 0; i < n; ++i) {
    src.emplace_back(uni(rng), uni(rng), 0.2 * uni(rng));  // a flattish block, like camera centres
    const bool inlier = i >= num_outliers;
    is_inlier.push_back(inlier);
    dst.push_back(inlier ? Eigen::Vector3d(truth * src.back() + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)))
                         : Eigen::Vector3d(uni(rng), uni(rng), uni(rng)));
  }
  RansacOptions options;
  options.max_error = 0.3;
  options.seed = 3;
  const auto report = EstimateSim3dRansac(src, dst, options);
  ASSERT_TRUE(report.success);
  std::printf("sim3 RANSAC %.0f%%: scale error %.3g (relative), rotation %.3g deg, translation %.3g\n", 100 * GetParam(),
              std::abs(report.model.scale / truth.scale - 1), RotationErrorDeg(report.model.rotation, truth.rotation),
              (report.model.translation - truth.translation).norm());
  // Measured (30% / 50%): relative scale error 1.2e-5 / 4.4e-6, rotation 0.0007 / 0.0016 deg,
  // translation 0.0056 / 0.0077 (0.05 noise); asserted within 3x of the worse.
  EXPECT_NEAR(report.model.scale, truth.scale, 3.5e-5 * truth.scale);
  EXPECT_LT(RotationErrorDeg(report.model.rotation, truth.rotation), 0.0049);
  EXPECT_LT((report.model.translation - truth.translation).norm(), 0.023);
  EXPECT_EQ(report.inlier_mask, is_inlier);
}

INSTANTIATE_TEST_SUITE_P(Ratios, Sim3dRansacOutliers, ::testing::Values(0.3, 0.5));

TEST(EstimateSim3dRansac, PluggableResidual) {
  // A residual that only looks at x: every correspondence agrees with the identity on x.
  const std::vector<Eigen::Vector3d> src = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, 1}};
  std::vector<Eigen::Vector3d> dst = src;
  dst[4].y() += 100;  // an outlier for the 3D distance, not for the x-only residual
  RansacOptions options;
  options.max_error = 1e-6;
  const auto by_distance = EstimateSim3dRansac(src, dst, options);
  ASSERT_TRUE(by_distance.success);
  EXPECT_EQ(by_distance.num_inliers, 4u);
  size_t calls = 0;
  const SimilarityResidual x_only = [&](const Sim3d& sim, size_t i) {
    ++calls;
    const double d = dst[i].x() - (sim * src[i]).x();
    return d * d;
  };
  const auto by_x = EstimateSim3dRansac(src, dst, options, x_only);
  ASSERT_TRUE(by_x.success);
  EXPECT_EQ(by_x.num_inliers, 5u);
  EXPECT_GT(calls, 0u);
}

TEST(EstimateSim3dRansac, DegenerateAndAllOutliersFail) {
  std::vector<Eigen::Vector3d> src, dst;
  for (int i = 0; i < 20; ++i) {
    src.emplace_back(i, 2 * i, 3 * i);  // collinear
    dst.emplace_back(i, -i, 0.5 * i);
  }
  EXPECT_FALSE(EstimateSim3dRansac(src, dst, RansacOptions{}).success);
  Rng rng = MakeRng(2);
  std::uniform_real_distribution<double> uni(-100, 100);
  src.clear();
  dst.clear();
  for (int i = 0; i < 50; ++i) {
    src.emplace_back(uni(rng), uni(rng), uni(rng));
    dst.emplace_back(uni(rng), uni(rng), uni(rng));
  }
  RansacOptions options;
  options.max_error = 0.01;
  options.max_iterations = 500;
  EXPECT_FALSE(EstimateSim3dRansac(src, dst, options).success);
  EXPECT_THROW(EstimateSim3dRansac(src, {src[0]}, options), InputError);
}

}  // namespace
}  // namespace psfm
