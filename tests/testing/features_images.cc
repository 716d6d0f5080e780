#include "testing/features_images.h"

#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>

#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace psfm::testing {
namespace {
cv::Mat ToMat(const GrayImage& image) {
  return cv::Mat(image.height, image.width, CV_8UC1, const_cast<uint8_t*>(image.pixels.data())).clone();
}
GrayImage FromMat(const cv::Mat& mat) {
  GrayImage image;
  image.width = mat.cols;
  image.height = mat.rows;
  image.pixels.assign(mat.datastart, mat.dataend);
  return image;
}
}  // namespace

FeaturesTempDir::FeaturesTempDir() {
  static std::atomic<int> counter{0};
  const auto base = std::filesystem::temp_directory_path();
  for (int attempt = 0; attempt < 100; ++attempt) {
    const auto dir = base / ("psfm_features_test_" + std::to_string(getpid()) + "_" + std::to_string(counter++));
    if (std::filesystem::create_directory(dir)) {
      path_ = dir.string();
      return;
    }
  }
  throw std::runtime_error("cannot create a temporary directory");
}

FeaturesTempDir::~FeaturesTempDir() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

GrayImage MakeTexturedImage(int width, int height, uint64_t seed) {
  cv::theRNG().state = seed * 2654435761ULL + 1;
  cv::Mat sum = cv::Mat::zeros(height, width, CV_32F);
  for (double sigma : {1.5, 3.0, 6.0, 12.0}) {
    cv::Mat noise(height, width, CV_32F);
    cv::randn(noise, 0.0, 1.0);
    cv::GaussianBlur(noise, noise, cv::Size(0, 0), sigma);
    cv::normalize(noise, noise, 0, 1, cv::NORM_MINMAX);
    sum += noise;
  }
  cv::Mat out;
  cv::normalize(sum, sum, 0, 255, cv::NORM_MINMAX);
  sum.convertTo(out, CV_8U);
  return FromMat(out);
}

GrayImage WarpImage(const GrayImage& image, const Eigen::Matrix3d& H, int width, int height) {
  cv::Mat h;
  cv::eigen2cv(H, h);
  cv::Mat out;
  cv::warpPerspective(ToMat(image), out, h, cv::Size(width, height), cv::INTER_LINEAR, cv::BORDER_REFLECT);
  return FromMat(out);
}

bool WriteGrayImage(const std::string& path, const GrayImage& image) { return cv::imwrite(path, ToMat(image)); }

}  // namespace psfm::testing
