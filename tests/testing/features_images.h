// Test helpers of the features layer: a fresh temporary directory and synthetic textured
// images (multi-scale blurred Gaussian noise, rich in SIFT features), deterministic per seed.
#pragma once

#include <string>

#include <Eigen/Core>

#include "features/image_reader.h"

namespace psfm::testing {

// Creates a fresh directory under the system temp dir; removes it (recursively) on destruction.
class FeaturesTempDir {
 public:
  FeaturesTempDir();
  ~FeaturesTempDir();
  FeaturesTempDir(const FeaturesTempDir&) = delete;
  FeaturesTempDir& operator=(const FeaturesTempDir&) = delete;
  const std::string& path() const { return path_; }
  std::string File(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

// Sum of blurred Gaussian noise at several scales (sigma 1.5 .. 12 px), contrast-stretched.
GrayImage MakeTexturedImage(int width, int height, uint64_t seed);

// image2(x) = image1(H^-1 x): the copy seen through the homography H (pixels -> pixels).
GrayImage WarpImage(const GrayImage& image, const Eigen::Matrix3d& H, int width, int height);

// Writes a grey image as PNG or JPEG (by extension) with OpenCV; false on failure.
bool WriteGrayImage(const std::string& path, const GrayImage& image);

}  // namespace psfm::testing
