#include "testing/render_fixtures.h"

#include <unistd.h>

#include <atomic>
#include <filesystem>

#include <opencv2/imgproc.hpp>

namespace psfm::testing {

Terrain MakeTestTerrain(double min_x, double min_y, double max_x, double max_y, double relief_m,
                        double building_density, uint64_t seed) {
  TerrainOptions o;
  o.min_x_m = min_x, o.min_y_m = min_y, o.max_x_m = max_x, o.max_y_m = max_y;
  o.relief_m = relief_m;
  o.building_density = building_density;
  o.seed = seed;
  return MakeTerrain(o);
}

Rigid3d NadirPose(const Eigen::Vector3d& center) {
  Eigen::Matrix3d world_from_cam;
  world_from_cam.col(0) = Eigen::Vector3d::UnitX();
  world_from_cam.col(1) = -Eigen::Vector3d::UnitY();
  world_from_cam.col(2) = -Eigen::Vector3d::UnitZ();
  Rigid3d pose;
  pose.rotation = Eigen::Quaterniond(world_from_cam.transpose());
  pose.translation = -(pose.rotation * center);
  return pose;
}

Rigid3d LookAtPose(const Eigen::Vector3d& center, const Eigen::Vector3d& target) {
  const Eigen::Vector3d z = (target - center).normalized();
  Eigen::Vector3d x = Eigen::Vector3d::UnitX() - z * z.x();
  if (x.norm() < 1e-6) x = Eigen::Vector3d::UnitY() - z * z.y();
  x.normalize();
  Eigen::Matrix3d world_from_cam;
  world_from_cam.col(0) = x;
  world_from_cam.col(1) = z.cross(x);
  world_from_cam.col(2) = z;
  Rigid3d pose;
  pose.rotation = Eigen::Quaterniond(world_from_cam.transpose());
  pose.translation = -(pose.rotation * center);
  return pose;
}

Camera TestCamera(int width, int height, double focal_px, bool distortion) {
  Camera c = Camera::Pinhole(1, width, height, focal_px, focal_px, 0.5 * (width - 1) + 3.0, 0.5 * (height - 1) - 2.0);
  if (distortion) {
    c.params[kK1] = -0.06;
    c.params[kK2] = 0.02;
    c.params[kP1] = 0.0004;
    c.params[kP2] = -0.0003;
  }
  return c;
}

cv::Mat ToBgr(const RgbImage& image) {
  cv::Mat rgb(image.height, image.width, CV_8UC3, const_cast<uint8_t*>(image.data.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  return bgr;
}

cv::Mat ToGray(const RgbImage& image) {
  cv::Mat rgb(image.height, image.width, CV_8UC3, const_cast<uint8_t*>(image.data.data()));
  cv::Mat gray;
  cv::cvtColor(rgb, gray, cv::COLOR_RGB2GRAY);
  return gray;
}

std::string MakeTempDir(const std::string& prefix) {
  static std::atomic<int> counter{0};
  const auto dir = std::filesystem::temp_directory_path() /
                   (prefix + "-" + std::to_string(getpid()) + "-" + std::to_string(counter++));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir.string();
}

SurveyOptions TinySurvey(const std::string& format) {
  SurveyOptions o;
  o.num_images = 9;
  o.flight.image_width = 320;
  o.flight.image_height = 240;
  o.flight.focal_px = 260;
  o.flight.flight_height_m = 60;
  o.texel_per_gsd = 1.0;
  o.num_gcps = 5;
  o.image_format = format;
  o.num_threads = 2;
  o.seed = 3;
  return o;
}

}  // namespace psfm::testing
