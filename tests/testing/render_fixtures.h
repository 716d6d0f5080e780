// Test helpers for the renderer and the survey writer: small terrains, nadir poses and
// OpenCV views of rendered images.
#pragma once

#include <string>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "geometry/camera.h"
#include "geometry/rigid.h"
#include "synth/render.h"
#include "synth/survey.h"
#include "synth/terrain.h"

namespace psfm::testing {

// Terrain over [min_x, max_x] x [min_y, max_y] (m). relief_m = 0 and building_density = 0
// give the plane z = 0.
Terrain MakeTestTerrain(double min_x, double min_y, double max_x, double max_y, double relief_m,
                        double building_density, uint64_t seed = 7);

// Nadir camera pose at `center` (world), image x along +x (east), image y along -y (south).
Rigid3d NadirPose(const Eigen::Vector3d& center);

// Camera pose at `center` looking at `target`, image x roughly along +x.
Rigid3d LookAtPose(const Eigen::Vector3d& center, const Eigen::Vector3d& target);

// The camera the tests use: f = focal_px, principal point near the centre, optional distortion.
Camera TestCamera(int width, int height, double focal_px, bool distortion);

// Grey (CV_8U) and BGR (CV_8UC3) copies of a rendered RGB image.
cv::Mat ToGray(const RgbImage& image);
cv::Mat ToBgr(const RgbImage& image);

// A fresh empty directory under the system temp dir (removed by the caller or left for the OS).
std::string MakeTempDir(const std::string& prefix);

// A tiny survey: 9 small images (320x240) at 60 m with a coarse texture and 5 GCPs, so a run takes
// about 1 s; format "jpg" or "png".
SurveyOptions TinySurvey(const std::string& format);

}  // namespace psfm::testing
