#include "geometry/camera.h"

#include <cstdio>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include "core/check.h"

namespace psfm {
namespace {

// The realistic drone lens of the brief: 4000 x 3000 px, f = 3000 px.
Camera DistortedCamera() {
  Camera c = Camera::Pinhole(1, 4000, 3000, 3000, 3010, 2003.5, 1497.25);
  c.params[kK1] = -0.12;
  c.params[kK2] = 0.08;
  c.params[kK3] = -0.01;
  c.params[kP1] = 5e-4;
  c.params[kP2] = -3e-4;
  return c;
}

// Measured 6.4e-13 / 8.6e-13 / 9.4e-13 px in the three tests below (double round-off at
// 4000 px); asserted within 3x.
constexpr double kMaxRoundTripErrorPx = 2.8e-12;

TEST(Camera, UnprojectProjectRoundTripOverWholeImage) {
  const Camera c = DistortedCamera();
  double max_err = 0;
  for (int v = 0; v <= 3000; v += 50) {
    for (int u = 0; u <= 4000; u += 50) {
      const Eigen::Vector2d px(u, v);
      const Eigen::Vector2d back = NormalizedToImage(c, ImageToNormalized(c, px));
      max_err = std::max(max_err, (back - px).norm());
      // Through the bearing and the cheirality-checked projection as well.
      Eigen::Vector2d px2;
      ASSERT_TRUE(ProjectToImage(c, 7.0 * ImageToBearing(c, px), &px2));
      max_err = std::max(max_err, (px2 - px).norm());
    }
  }
  std::printf("max error %.3g px\n", max_err);
  EXPECT_LT(max_err, kMaxRoundTripErrorPx);
}

TEST(Camera, ProjectUnprojectRoundTripOfPoints) {
  const Camera c = DistortedCamera();
  double max_err = 0;
  for (double x = -0.65; x <= 0.65; x += 0.05) {
    for (double y = -0.5; y <= 0.5; y += 0.05) {
      const Eigen::Vector3d X(x * 20, y * 20, 20);
      Eigen::Vector2d px;
      ASSERT_TRUE(ProjectToImage(c, X, &px));
      const Eigen::Vector3d b = ImageToBearing(c, px);
      max_err = std::max(max_err, (b - X.normalized()).norm() * c.fx());  // ~pixels
    }
  }
  std::printf("max error %.3g px\n", max_err);
  EXPECT_LT(max_err, kMaxRoundTripErrorPx);
}

TEST(Camera, AgreesWithOpenCvProjectPoints) {
  const Camera c = DistortedCamera();
  std::vector<cv::Point3d> object;
  for (double x = -0.7; x <= 0.7; x += 0.1)
    for (double y = -0.52; y <= 0.52; y += 0.08) object.emplace_back(x * 3, y * 3, 3);
  const cv::Matx33d K(c.fx(), 0, c.cx(), 0, c.fy(), c.cy(), 0, 0, 1);
  // OpenCV order: k1, k2, p1, p2, k3.
  const std::vector<double> dist = {c.params[kK1], c.params[kK2], c.params[kP1], c.params[kP2], c.params[kK3]};
  std::vector<cv::Point2d> projected;
  cv::projectPoints(object, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, dist, projected);
  double max_err = 0;
  for (size_t i = 0; i < object.size(); ++i) {
    Eigen::Vector2d px;
    ASSERT_TRUE(ProjectToImage(c, Eigen::Vector3d(object[i].x, object[i].y, object[i].z), &px));
    max_err = std::max(max_err, (px - Eigen::Vector2d(projected[i].x, projected[i].y)).norm());
  }
  std::printf("max error %.3g px\n", max_err);
  EXPECT_LT(max_err, kMaxRoundTripErrorPx);
}

TEST(Camera, TemplatedProjectionMatchesAndRejectsBehind) {
  const Camera c = DistortedCamera();
  const double X[3] = {0.3, -0.2, 2.0};
  double px[2], px_unchecked[2];
  ASSERT_TRUE(BrownProject(c.params.data(), X, px));
  BrownProjectUnchecked(c.params.data(), X, px_unchecked);
  EXPECT_EQ(px[0], px_unchecked[0]);
  EXPECT_EQ(px[1], px_unchecked[1]);
  const double behind[3] = {0.3, -0.2, -2.0};
  double untouched[2] = {-1, -1};
  EXPECT_FALSE(BrownProject(c.params.data(), behind, untouched));
  EXPECT_EQ(untouched[0], -1);
  const double on_plane[3] = {1, 1, 0};
  EXPECT_FALSE(BrownProject(c.params.data(), on_plane, untouched));
}

TEST(Camera, PinholeHelpers) {
  const Camera c = Camera::Pinhole(3, 640, 480, 500, 600, 320, 240);
  EXPECT_FALSE(c.HasDistortion());
  EXPECT_DOUBLE_EQ(c.MeanFocal(), 550);
  const Eigen::Vector2d n = ImageToNormalized(c, {820, 840});
  EXPECT_DOUBLE_EQ(n.x(), 1.0);
  EXPECT_DOUBLE_EQ(n.y(), 1.0);
}

void ExpectColmapRoundTrip(const std::string& model, const std::vector<double>& params) {
  const Camera c = CameraFromColmap(5, model, 4000, 3000, params);
  EXPECT_EQ(c.camera_id, 5u);
  EXPECT_EQ(c.width, 4000);
  EXPECT_EQ(c.height, 3000);
  std::string model_out;
  std::vector<double> params_out;
  CameraToColmap(c, &model_out, &params_out);
  const Camera back = CameraFromColmap(5, model_out, 4000, 3000, params_out);
  EXPECT_EQ(back.params, c.params) << model << " -> " << model_out;
}

TEST(CameraColmap, ExactRoundTripForEachModel) {
  ExpectColmapRoundTrip("SIMPLE_PINHOLE", {3000, 2000, 1500});
  ExpectColmapRoundTrip("PINHOLE", {3000, 3010, 2000, 1500});
  ExpectColmapRoundTrip("SIMPLE_RADIAL", {3000, 2000, 1500, -0.1});
  ExpectColmapRoundTrip("RADIAL", {3000, 2000, 1500, -0.1, 0.05});
  ExpectColmapRoundTrip("OPENCV", {3000, 3010, 2000, 1500, -0.12, 0.08, 5e-4, -3e-4});
  ExpectColmapRoundTrip("FULL_OPENCV", {3000, 3010, 2000, 1500, -0.12, 0.08, 5e-4, -3e-4, -0.01, 0, 0, 0});
}

TEST(CameraColmap, ParameterMapping) {
  const Camera c = CameraFromColmap(1, "FULL_OPENCV", 10, 10, {1, 2, 3, 4, 5, 6, 7, 8, 9, 0, 0, 0});
  const std::array<double, kNumBrownParams> expected = {1, 2, 3, 4, 5, 6, 9, 7, 8};  // k3 is 9, p1 p2 are 7 8
  EXPECT_EQ(c.params, expected);
  const Camera r = CameraFromColmap(1, "SIMPLE_RADIAL", 10, 10, {100, 5, 6, 0.2});
  EXPECT_EQ(r.fx(), 100);
  EXPECT_EQ(r.fy(), 100);
  EXPECT_EQ(r.params[kK1], 0.2);
  std::string model;
  std::vector<double> params;
  CameraToColmap(Camera::Pinhole(1, 10, 10, 7, 8, 5, 5), &model, &params);
  EXPECT_EQ(model, "PINHOLE");
  CameraToColmap(r, &model, &params);
  EXPECT_EQ(model, "OPENCV");
  CameraToColmap(c, &model, &params);
  EXPECT_EQ(model, "FULL_OPENCV");
}

TEST(CameraColmap, InexactModelsThrow) {
  EXPECT_THROW(CameraFromColmap(1, "OPENCV_FISHEYE", 10, 10, {1, 1, 5, 5, 0, 0, 0, 0}), InputError);
  EXPECT_THROW(CameraFromColmap(1, "FULL_OPENCV", 10, 10, {1, 1, 5, 5, 0, 0, 0, 0, 0, 0.1, 0, 0}), InputError);
  EXPECT_THROW(CameraFromColmap(1, "NO_SUCH_MODEL", 10, 10, {1}), InputError);
  EXPECT_THROW(CameraFromColmap(1, "PINHOLE", 10, 10, {1, 1, 5}), InputError);  // wrong count
  EXPECT_THROW(CameraFromColmap(1, "PINHOLE", 10, 10, {1, 0, 5, 5}), InputError);  // fy = 0
  EXPECT_THROW(CameraFromColmap(1, "SIMPLE_RADIAL", 10, 10, {1, 5, 5, NAN}), InputError);
  try {
    CameraFromColmap(7, "FULL_OPENCV", 10, 10, {1, 1, 5, 5, 0, 0, 0, 0, 0, 0, 0.2, 0});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("k4/k5/k6"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("camera 7"), std::string::npos);
  }
}

TEST(CameraColmap, ModelIds) {
  EXPECT_EQ(ColmapModelId("SIMPLE_PINHOLE"), 0);
  EXPECT_EQ(ColmapModelId("OPENCV"), 4);
  EXPECT_EQ(ColmapModelId("FULL_OPENCV"), 6);
  EXPECT_EQ(ColmapModelId("BOGUS"), -1);
  EXPECT_EQ(ColmapModelName(1), "PINHOLE");
  EXPECT_EQ(ColmapModelName(10), "THIN_PRISM_FISHEYE");
  EXPECT_EQ(ColmapModelName(11), "");
  EXPECT_EQ(ColmapModelName(-1), "");
}

}  // namespace
}  // namespace psfm
