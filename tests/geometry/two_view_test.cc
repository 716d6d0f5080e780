#include "geometry/two_view.h"

#include <cstdio>

#include <gtest/gtest.h>

#include "core/check.h"
#include "core/random.h"
#include "geometry/essential.h"
#include "testing/geometry_synthetic.h"

namespace psfm {
namespace {

using testing::DirectionErrorDeg;
using testing::MakeSyntheticTwoView;
using testing::RotationErrorDeg;

size_t CountTrueInliers(const std::vector<int>& inliers, const std::vector<char>& is_inlier) {
  size_t n = 0;
  for (int i : inliers) n += is_inlier[i];
  return n;
}

TEST(VerifyTwoView, GeneralSceneIsCalibrated) {
  const auto s = MakeSyntheticTwoView(31, 400, 0.3, 0.5);
  TwoViewOptions options;
  options.seed = 1;
  const TwoViewGeometry g = VerifyTwoView(s.camera, s.camera, s.pixels1, s.pixels2, options);
  ASSERT_EQ(g.config, TwoViewConfig::kCalibrated);
  EXPECT_LT(RotationErrorDeg(g.cam2_from_cam1.rotation, s.cam2_from_cam1.rotation), 0.1);
  EXPECT_LT(DirectionErrorDeg(g.cam2_from_cam1.translation, s.cam2_from_cam1.translation), 0.5);
  EXPECT_GE(CountTrueInliers(g.inliers, s.is_inlier), 0.95 * 280);
  EXPECT_LE(g.inliers.size(), 280 + 12u);
  // E is the true essential matrix (up to scale and sign), F the true fundamental matrix: both
  // put the true inliers on their epipolar lines to within the pixel noise.
  const double e_error = testing::ProjectiveDistance(g.E, EssentialFromPose(s.cam2_from_cam1));
  const double f_error = testing::ProjectiveDistance(g.F, testing::TrueFundamental(s));
  const double f_dist = testing::MeanEpipolarDistancePx(g.F, s);
  std::printf("E error %.5f, F error %.5f, F epipolar distance %.3f px\n", e_error, f_error, f_dist);
  // Measured: E error 8.3e-4, F error 9e-5, distance 0.66 px (the 0.5 px noise in both images).
  EXPECT_LT(e_error, 2.5e-3);
  EXPECT_LT(f_error, 2.7e-4);
  EXPECT_LT(f_dist, 1.0);
  // H was estimated too, and explains at most max_h_inlier_ratio of the E inliers (a 3-D scene).
  ASSERT_FALSE(g.H.isZero());
  size_t h_inliers = 0;
  for (int i : g.inliers)
    h_inliers += ((g.H * s.pixels1[i].homogeneous()).hnormalized() - s.pixels2[i]).norm() < options.max_error_px;
  std::printf("H inliers %zu of %zu\n", h_inliers, g.inliers.size());
  EXPECT_GE(h_inliers, 4u);
  EXPECT_LT(h_inliers, options.max_h_inlier_ratio * g.inliers.size());
}

TEST(VerifyTwoView, DistortedCameraIsCalibrated) {
  // Same geometry seen through a distorted lens: bearings and undistortion make it exact.
  auto s = MakeSyntheticTwoView(32, 300, 0.3, 0.5);
  Camera lens = s.camera;
  lens.params[kK1] = -0.12;
  lens.params[kK2] = 0.08;
  lens.params[kK3] = -0.01;
  lens.params[kP1] = 5e-4;
  lens.params[kP2] = -3e-4;
  for (size_t i = 0; i < s.pixels1.size(); ++i) {
    s.pixels1[i] = NormalizedToImage(lens, ImageToNormalized(s.camera, s.pixels1[i]));
    s.pixels2[i] = NormalizedToImage(lens, ImageToNormalized(s.camera, s.pixels2[i]));
  }
  const TwoViewGeometry g = VerifyTwoView(lens, lens, s.pixels1, s.pixels2, TwoViewOptions{});
  ASSERT_EQ(g.config, TwoViewConfig::kCalibrated);
  EXPECT_LT(RotationErrorDeg(g.cam2_from_cam1.rotation, s.cam2_from_cam1.rotation), 0.1);
  EXPECT_LT(DirectionErrorDeg(g.cam2_from_cam1.translation, s.cam2_from_cam1.translation), 0.5);
}

TEST(VerifyTwoView, WithoutIntrinsicsIsUncalibrated) {
  const auto s = MakeSyntheticTwoView(33, 300, 0.3, 0.5);
  TwoViewOptions options;
  options.use_known_intrinsics = false;
  const TwoViewGeometry g = VerifyTwoView(s.camera, s.camera, s.pixels1, s.pixels2, options);
  ASSERT_EQ(g.config, TwoViewConfig::kUncalibrated);
  EXPECT_GE(CountTrueInliers(g.inliers, s.is_inlier), 0.95 * 210);
  EXPECT_EQ(g.E, Eigen::Matrix3d::Zero());
  // x2^T F x1 ~ 0 on the true inliers (undistorted pixels; this camera has no distortion).
  double max_alg = 0;
  for (size_t i = 0; i < s.pixels1.size(); ++i)
    if (s.is_inlier[i])
      max_alg = std::max(max_alg, std::abs(s.pixels2[i].homogeneous().dot(g.F * s.pixels1[i].homogeneous())) /
                                      (g.F * s.pixels1[i].homogeneous()).head<2>().norm());
  EXPECT_LT(max_alg, 5.0);  // point-to-epipolar-line distance, pixels
}

TEST(VerifyTwoView, PlanarSceneIsPlanarOrPanoramic) {
  const Camera camera = testing::GeometryTestCamera();
  Rigid3d cam2_from_cam1;
  cam2_from_cam1.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.05, Eigen::Vector3d(0.2, 1, 0).normalized()));
  cam2_from_cam1.translation = Eigen::Vector3d(1.5, 0.1, 0.05);
  Rng rng = MakeRng(4);
  std::uniform_real_distribution<double> uni(-4, 4);
  std::normal_distribution<double> noise(0, 0.5);
  std::vector<Eigen::Vector2d> p1, p2;
  while (p1.size() < 300) {
    const Eigen::Vector3d X(uni(rng), uni(rng), 10.0);  // the ground plane of a nadir view
    Eigen::Vector2d a, b;
    if (!ProjectToImage(camera, X, &a) || !ProjectToImage(camera, cam2_from_cam1 * X, &b)) continue;
    if (b.x() < 0 || b.y() < 0 || b.x() > 3999 || b.y() > 2999) continue;
    p1.push_back(a + Eigen::Vector2d(noise(rng), noise(rng)));
    p2.push_back(b + Eigen::Vector2d(noise(rng), noise(rng)));
  }
  const TwoViewGeometry g = VerifyTwoView(camera, camera, p1, p2, TwoViewOptions{});
  EXPECT_EQ(g.config, TwoViewConfig::kPlanarOrPanoramic);
  EXPECT_GE(g.inliers.size(), 280u);
  // H is the plane's homography: it maps the (noisy) view-1 pixels onto view 2 within the noise.
  double max_transfer = 0, sum_transfer = 0;
  for (size_t i = 0; i < p1.size(); ++i) {
    const double e = ((g.H * p1[i].homogeneous()).hnormalized() - p2[i]).norm();
    max_transfer = std::max(max_transfer, e);
    sum_transfer += e;
  }
  std::printf("H transfer: mean %.3f max %.3f px\n", sum_transfer / p1.size(), max_transfer);
  // Measured: mean 0.89 px (the noise of both images), max 2.7 px.
  EXPECT_LT(sum_transfer / p1.size(), 1.5);
  EXPECT_LT(max_transfer, 4.0);
}

TEST(VerifyTwoView, PureRotationIsPlanarOrPanoramic) {
  auto s = MakeSyntheticTwoView(38, 300, 0.0, 0.5);
  // Re-observe the points from the same centre with a rotated camera (a panorama).
  const Eigen::Quaterniond R(Eigen::AngleAxisd(0.08, Eigen::Vector3d(0.1, 1, 0.2).normalized()));
  Rng rng = MakeRng(6);
  std::normal_distribution<double> noise(0, 0.5);
  std::vector<Eigen::Vector2d> p1, p2;
  for (const auto& X : s.points) {
    Eigen::Vector2d a, b;
    if (!ProjectToImage(s.camera, X, &a) || !ProjectToImage(s.camera, R * X, &b)) continue;
    p1.push_back(a + Eigen::Vector2d(noise(rng), noise(rng)));
    p2.push_back(b + Eigen::Vector2d(noise(rng), noise(rng)));
  }
  const TwoViewGeometry g = VerifyTwoView(s.camera, s.camera, p1, p2, TwoViewOptions{});
  EXPECT_EQ(g.config, TwoViewConfig::kPlanarOrPanoramic);
}

TEST(VerifyTwoView, TooFewMatchesAreDegenerate) {
  const auto s = MakeSyntheticTwoView(34, 10, 0.0, 0.5);
  const TwoViewGeometry g = VerifyTwoView(s.camera, s.camera, s.pixels1, s.pixels2, TwoViewOptions{});
  EXPECT_EQ(g.config, TwoViewConfig::kDegenerate);
  EXPECT_TRUE(g.inliers.empty());
}

TEST(VerifyTwoView, RandomMatchesAreDegenerate) {
  const auto s = MakeSyntheticTwoView(35, 200, 1.0, 0.0);
  TwoViewOptions options;
  options.max_error_px = 1.0;
  options.max_iterations = 2000;
  options.min_num_inliers = 30;
  const TwoViewGeometry g = VerifyTwoView(s.camera, s.camera, s.pixels1, s.pixels2, options);
  EXPECT_EQ(g.config, TwoViewConfig::kDegenerate);
}

TEST(VerifyTwoView, DeterministicForSeed) {
  const auto s = MakeSyntheticTwoView(36, 300, 0.4, 0.5);
  TwoViewOptions options;
  options.seed = 5;
  const TwoViewGeometry a = VerifyTwoView(s.camera, s.camera, s.pixels1, s.pixels2, options);
  const TwoViewGeometry b = VerifyTwoView(s.camera, s.camera, s.pixels1, s.pixels2, options);
  EXPECT_EQ(a.config, b.config);
  EXPECT_EQ(a.inliers, b.inliers);
  EXPECT_EQ(a.F, b.F);
  EXPECT_EQ(a.H, b.H);
}

TEST(VerifyTwoView, BadInputThrows) {
  const auto s = MakeSyntheticTwoView(37, 20, 0.0, 0.5);
  std::vector<Eigen::Vector2d> shorter(s.pixels2.begin(), s.pixels2.end() - 1);
  EXPECT_THROW(VerifyTwoView(s.camera, s.camera, s.pixels1, shorter, TwoViewOptions{}), InputError);
  TwoViewOptions bad;
  bad.max_error_px = 0;
  EXPECT_THROW(VerifyTwoView(s.camera, s.camera, s.pixels1, s.pixels2, bad), InputError);
  Camera no_focal = s.camera;
  no_focal.params[kFx] = 0;
  EXPECT_THROW(VerifyTwoView(no_focal, s.camera, s.pixels1, s.pixels2, TwoViewOptions{}), InputError);
}

}  // namespace
}  // namespace psfm
