#include "synth/render.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include "core/check.h"
#include "testing/render_fixtures.h"

namespace psfm {
namespace {

using testing::MakeTestTerrain;
using testing::NadirPose;
using testing::TestCamera;

RenderOptions NoiselessOptions(double texel_m) {
  RenderOptions o;
  o.texel_m = texel_m;
  o.noise_sigma_dn = 0;
  o.num_threads = 2;
  return o;
}

TEST(TerrainRenderer, FlatGroundPixelEqualsShadedAlbedo) {
  // Plane z = 0, 1 cm texels seen at ~1 cm per pixel: each pixel shows the shaded albedo of
  // its world point (up to the texture's bilinear interpolation).
  const Terrain terrain = MakeTestTerrain(0, 0, 20, 20, 0, 0);
  const RenderOptions options = NoiselessOptions(0.01);
  const TerrainRenderer renderer(terrain, {}, options);
  const Camera camera = TestCamera(160, 120, 1000, true);
  const Eigen::Vector3d center(9.0, 10.5, 10.0);
  const Rigid3d pose = NadirPose(center);
  const RgbImage image = renderer.Render(camera, pose, 0);
  std::vector<double> errors;
  for (int y = 0; y < camera.height; y += 3) {
    for (int x = 0; x < camera.width; x += 3) {
      const Eigen::Vector3d dir = pose.rotation.inverse() * ImageToBearing(camera, Eigen::Vector2d(x, y));
      const auto hit = renderer.CastRay(center, dir);
      ASSERT_TRUE(hit.has_value());
      EXPECT_NEAR(hit->point.z(), 0.0, 1e-6);
      EXPECT_EQ(hit->kind, SurfaceKind::kGround);
      const Eigen::Vector3d expected = ShadeAlbedo(terrain.Albedo(hit->point), hit->normal, options);
      for (int c = 0; c < 3; ++c) errors.push_back(std::abs(image.Pixel(x, y)[c] - expected[c]));
    }
  }
  std::sort(errors.begin(), errors.end());
  double mean = 0;
  for (double e : errors) mean += e / errors.size();
  EXPECT_LT(mean, 2.0);
  EXPECT_LT(errors[errors.size() * 95 / 100], 5.0);
}

TEST(TerrainRenderer, MarkerPixelsHaveExactColours) {
  // Inside the checker squares of a target the albedo is constant: the pixel is exactly the
  // shaded marker albedo (8-bit rounding of texture and output only).
  const Terrain terrain = MakeTestTerrain(0, 0, 20, 20, 0, 0);
  const GroundMarker marker{Eigen::Vector2d(10, 10), 2.0};
  const RenderOptions options = NoiselessOptions(0.02);
  const TerrainRenderer renderer(terrain, {marker}, options);
  const Camera camera = TestCamera(200, 200, 400, false);
  const Rigid3d pose = NadirPose(Eigen::Vector3d(10, 10, 10));
  const RgbImage image = renderer.Render(camera, pose, 0);
  for (const Eigen::Vector2d& d : {Eigen::Vector2d(0.5, 0.5), Eigen::Vector2d(-0.5, -0.5), Eigen::Vector2d(0.5, -0.5),
                                  Eigen::Vector2d(-0.5, 0.5)}) {
    const Eigen::Vector3d world(10 + d.x(), 10 + d.y(), 0);
    Eigen::Vector2d px;
    ASSERT_TRUE(renderer.IsVisible(camera, pose, world, 0, 0.01, &px));
    const bool white = (d.x() >= 0) == (d.y() >= 0);
    const double albedo = std::lround((white ? 0.96 : 0.04) * 255) / 255.0;
    const double expected = ShadeAlbedo(Eigen::Vector3d::Constant(albedo), Eigen::Vector3d::UnitZ(), options).x();
    const int x = static_cast<int>(std::lround(px.x())), y = static_cast<int>(std::lround(px.y()));
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(image.Pixel(x, y)[c], expected, 1.0) << "offset " << d.transpose();
  }
}

TEST(TerrainRenderer, ImageHasTextureContrast) {
  const Terrain terrain = MakeTestTerrain(-80, -80, 80, 80, 12, 0.3);
  const TerrainRenderer renderer(terrain, {}, NoiselessOptions(0.06));
  const Camera camera = TestCamera(400, 300, 700, true);
  const cv::Mat gray = testing::ToGray(renderer.Render(camera, NadirPose(Eigen::Vector3d(0, 0, 60)), 0));
  cv::Scalar mean, stddev;
  cv::meanStdDev(gray, mean, stddev);
  EXPECT_GT(stddev[0], 25.0);
  EXPECT_GT(mean[0], 40.0);
  EXPECT_LT(mean[0], 200.0);
  // Local contrast everywhere: every 20x20 block has a grey-level spread of at least 10.
  int flat_blocks = 0;
  for (int y = 0; y + 20 <= gray.rows; y += 20)
    for (int x = 0; x + 20 <= gray.cols; x += 20) {
      double lo, hi;
      cv::minMaxLoc(gray(cv::Rect(x, y, 20, 20)), &lo, &hi);
      flat_blocks += hi - lo < 10;
    }
  EXPECT_LT(flat_blocks, 15);  // of 300
}

TEST(TerrainRenderer, CastRayHitsRoofWallAndGround) {
  const Terrain terrain = MakeTestTerrain(0, 0, 128, 128, 8, 0.5);
  ASSERT_FALSE(terrain.buildings.empty());
  const TerrainRenderer renderer(terrain, {}, NoiselessOptions(0.2));
  const Building& b = terrain.buildings.front();
  const Eigen::Vector2d mid = 0.5 * (b.min_xy + b.max_xy);
  auto roof = renderer.CastRay(Eigen::Vector3d(mid.x(), mid.y(), 100), Eigen::Vector3d(0, 0, -1));
  ASSERT_TRUE(roof.has_value());
  EXPECT_EQ(roof->kind, SurfaceKind::kRoof);
  EXPECT_NEAR(roof->point.z(), b.top_z, 1e-9);
  EXPECT_NEAR(roof->t, 100 - b.top_z, 1e-9);
  // Horizontal-ish ray at half height towards the west wall.
  const double z = 0.5 * (b.top_z + terrain.GroundHeight(b.min_xy.x(), mid.y()));
  auto wall = renderer.CastRay(Eigen::Vector3d(b.min_xy.x() - 3, mid.y(), z + 0.3), Eigen::Vector3d(1, 0, -0.1));
  ASSERT_TRUE(wall.has_value());
  EXPECT_EQ(wall->kind, SurfaceKind::kWall);
  EXPECT_NEAR(wall->point.x(), b.min_xy.x(), 1e-9);
  EXPECT_NEAR(wall->normal.x(), -1, 1e-12);
  // Ground next to the building: on the relief.
  const Eigen::Vector2d street(b.min_xy.x() - 2, mid.y());
  auto ground = renderer.CastRay(Eigen::Vector3d(street.x(), street.y(), 50), Eigen::Vector3d(0, 0, -1));
  ASSERT_TRUE(ground.has_value());
  EXPECT_EQ(ground->kind, SurfaceKind::kGround);
  EXPECT_NEAR(ground->point.z(), terrain.GroundHeight(street.x(), street.y()), 5e-3);
  // Upward rays and rays leaving the extent miss.
  EXPECT_FALSE(renderer.CastRay(Eigen::Vector3d(64, 64, 50), Eigen::Vector3d(0, 0, 1)).has_value());
  EXPECT_FALSE(renderer.CastRay(Eigen::Vector3d(64, 64, 50), Eigen::Vector3d(1, 0, -0.01)).has_value());
  // A point under the roof is occluded from above.
  const Camera camera = TestCamera(200, 200, 200, false);
  const Eigen::Vector3d under(mid.x(), mid.y(), b.top_z - 1);
  EXPECT_FALSE(renderer.IsVisible(camera, NadirPose(Eigen::Vector3d(mid.x(), mid.y(), 80)), under, 0, 0.05, nullptr));
}

TEST(TerrainRenderer, DeterministicAndIndependentOfThreads) {
  const Terrain terrain = MakeTestTerrain(-40, -40, 40, 40, 6, 0.3);
  RenderOptions options;
  options.texel_m = 0.1;
  options.seed = 5;
  const TerrainRenderer renderer(terrain, {}, options);
  const Camera camera = TestCamera(120, 90, 120, true);
  const Rigid3d pose = NadirPose(Eigen::Vector3d(0, 0, 50));
  const RgbImage a = renderer.Render(camera, pose, 3, 1);
  const RgbImage b = renderer.Render(camera, pose, 3, 2);
  const RgbImage c = renderer.Render(camera, pose, 4, 2);
  EXPECT_EQ(a.data, b.data);
  EXPECT_NE(a.data, c.data);  // another image index: other sensor noise
}

TEST(TerrainRenderer, FootprintFilteringAvoidsAliasing) {
  // A render at half resolution equals the full-resolution render box-downsampled: the
  // texture is filtered by the pixel footprint instead of point-sampled.
  const Terrain terrain = MakeTestTerrain(-60, -60, 60, 60, 6, 0);
  const TerrainRenderer renderer(terrain, {}, NoiselessOptions(0.03));
  const Rigid3d pose = NadirPose(Eigen::Vector3d(0, 0, 80));
  const Camera small = Camera::Pinhole(1, 160, 120, 200, 200, 79.5, 59.5);
  const Camera large = Camera::Pinhole(1, 640, 480, 800, 800, 319.5, 239.5);
  const cv::Mat gray_small = testing::ToGray(renderer.Render(small, pose, 0));
  cv::Mat gray_large = testing::ToGray(renderer.Render(large, pose, 0)), down;
  cv::resize(gray_large, down, gray_small.size(), 0, 0, cv::INTER_AREA);
  cv::Mat diff;
  cv::absdiff(gray_small, down, diff);
  cv::Scalar mean_small, std_small;
  cv::meanStdDev(gray_small, mean_small, std_small);
  EXPECT_LT(cv::mean(diff)[0], 0.25 * std_small[0]) << "texture std " << std_small[0];
}

TEST(TerrainRenderer, SiftMatchesAgreeWithGroundTruthPose) {
  // Two overlapping nadir views (80 % overlap) of a terrain with relief and buildings.
  const Terrain terrain = MakeTestTerrain(-110, -90, 130, 90, 12, 0.3);
  RenderOptions options;
  options.texel_m = 0.8 * 100.0 / 700.0;
  const TerrainRenderer renderer(terrain, {}, options);
  const Camera camera = TestCamera(800, 600, 700, true);
  const Rigid3d pose1 = NadirPose(Eigen::Vector3d(0, 0, 100));
  const Rigid3d pose2 = NadirPose(Eigen::Vector3d(23, 2, 101));
  const cv::Mat g1 = testing::ToGray(renderer.Render(camera, pose1, 0));
  const cv::Mat g2 = testing::ToGray(renderer.Render(camera, pose2, 1));
  auto sift = cv::SIFT::create(4000);
  std::vector<cv::KeyPoint> k1, k2;
  cv::Mat d1, d2;
  sift->detectAndCompute(g1, cv::noArray(), k1, d1);
  sift->detectAndCompute(g2, cv::noArray(), k2, d2);
  EXPECT_GT(k1.size(), 1000u);
  EXPECT_GT(k2.size(), 1000u);
  cv::BFMatcher matcher(cv::NORM_L2);
  std::vector<std::vector<cv::DMatch>> knn;
  matcher.knnMatch(d1, d2, knn, 2);
  // Ground-truth epipolar check: Sampson distance (pixels) under E = [t]x R of 2 from 1.
  const Rigid3d rel = pose2 * pose1.Inverse();
  const Eigen::Vector3d t = rel.translation;
  Eigen::Matrix3d tx;
  tx << 0, -t.z(), t.y(), t.z(), 0, -t.x(), -t.y(), t.x(), 0;
  const Eigen::Matrix3d E = tx * rel.rotation.toRotationMatrix();
  int num_matches = 0, num_inliers = 0;
  for (const auto& m : knn) {
    if (m.size() < 2 || m[0].distance > 0.8 * m[1].distance) continue;
    ++num_matches;
    const cv::Point2f& a = k1[m[0].queryIdx].pt;
    const cv::Point2f& b = k2[m[0].trainIdx].pt;
    const Eigen::Vector3d x1 = ImageToNormalized(camera, Eigen::Vector2d(a.x, a.y)).homogeneous();
    const Eigen::Vector3d x2 = ImageToNormalized(camera, Eigen::Vector2d(b.x, b.y)).homogeneous();
    const Eigen::Vector3d Ex1 = E * x1, Etx2 = E.transpose() * x2;
    const double r = x2.dot(Ex1);
    const double sampson = r * r / (Ex1.head<2>().squaredNorm() + Etx2.head<2>().squaredNorm());
    num_inliers += std::sqrt(sampson) * camera.fx() < 2.0;
  }
  ASSERT_GT(num_matches, 300);
  EXPECT_GT(static_cast<double>(num_inliers) / num_matches, 0.8) << num_inliers << " / " << num_matches;
}

TEST(RenderOptions, CheckNamesTheBadField) {
  RenderOptions o;
  EXPECT_NO_THROW(o.Check());
  o.texel_m = 0;
  EXPECT_THROW(o.Check(), InputError);
  o = RenderOptions();
  o.sun_direction = Eigen::Vector3d(0, 0, -1);
  try {
    o.Check();
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("sun_direction"), std::string::npos);
  }
  const Terrain empty;  // zero extent
  EXPECT_THROW(TerrainRenderer(empty, {}, RenderOptions()), InputError);
}

}  // namespace
}  // namespace psfm
