// OpenCV SIFT adapter (the only file that includes opencv2/features2d).
#include "features/sift.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <tuple>
#include <numeric>

#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include "core/check.h"

namespace psfm {

void SiftOptions::Check() const {
  if (max_num_features < 1) throw InputError("SiftOptions.max_num_features must be >= 1");
  if (max_image_size < 16) throw InputError("SiftOptions.max_image_size must be >= 16 pixels");
  if (!(contrast_threshold > 0)) throw InputError("SiftOptions.contrast_threshold must be > 0");
  if (!(min_contrast_threshold > 0 && min_contrast_threshold <= contrast_threshold))
    throw InputError("SiftOptions.min_contrast_threshold must be in (0, SiftOptions.contrast_threshold]");
  if (!(edge_threshold > 0)) throw InputError("SiftOptions.edge_threshold must be > 0");
  if (max_num_orientations < 0) throw InputError("SiftOptions.max_num_orientations must be >= 0");
  if (num_octave_layers < 1) throw InputError("SiftOptions.num_octave_layers must be >= 1");
  if (!(sigma > 0)) throw InputError("SiftOptions.sigma must be > 0");
}

namespace {

// OpenCV's SIFT (4.6, and later versions unless enable_precise_upscale) doubles the image for
// its first octave with a bilinear resize, whose pixel X samples the input at X / 2 - 0.25, and
// reports keypoints at X / 2: every keypoint, at every octave, lies 0.25 px right of and below
// the image structure it marks. Uncorrected, that is a principal-point error of (0.25, 0.25) px
// the BA cannot see. Measured against COLMAP's VLFeat keypoints on a rendered survey, psfm's
// were +0.23 / +0.24 px off in x / y, at every scale and over the whole image; a hand-made
// blob image gives +0.257 / +0.246 px uncorrected (tests/features/sift_test.cc).
constexpr double kOpenCvSiftShiftPx = 0.25;

bool LargerScale(const cv::KeyPoint& a, const cv::KeyPoint& b) {
  if (a.size != b.size) return a.size > b.size;
  return a.response > b.response;
}

// The detected keypoints grouped by location: OpenCV emits one keypoint per orientation, with
// equal position, size, octave and response. With max_num_orientations == 0 every keypoint is
// its own group. At most max_num_orientations keypoints per group are kept (in OpenCV's order).
std::vector<std::vector<cv::KeyPoint>> GroupByLocation(std::vector<cv::KeyPoint> detected, int max_num_orientations) {
  std::vector<std::vector<cv::KeyPoint>> groups;
  std::map<std::tuple<float, float, float, int>, size_t> index;
  for (cv::KeyPoint& k : detected) {
    if (max_num_orientations == 0) {
      groups.push_back({k});
      continue;
    }
    const auto [it, inserted] = index.emplace(std::make_tuple(k.pt.x, k.pt.y, k.size, k.octave), groups.size());
    if (inserted) groups.emplace_back();
    std::vector<cv::KeyPoint>& g = groups[it->second];
    if (static_cast<int>(g.size()) < max_num_orientations) g.push_back(k);
  }
  return groups;
}

// The keypoints ExtractSift keeps, in stored order (see sift.h).
std::vector<cv::KeyPoint> CapKeypoints(std::vector<cv::KeyPoint> detected, const SiftOptions& options) {
  std::vector<std::vector<cv::KeyPoint>> groups = GroupByLocation(std::move(detected), options.max_num_orientations);
  // OpenCV's response is the interpolated |DoG|, so the keypoints passing contrast_threshold are
  // those with response * layers >= contrast_threshold.
  const float strong_response = static_cast<float>(options.contrast_threshold / options.num_octave_layers);
  using Group = std::vector<cv::KeyPoint>;
  // Strong locations first, largest scales first (COLMAP keeps the coarsest octaves when capping).
  const auto weak_begin = std::stable_partition(groups.begin(), groups.end(),
                                                [&](const Group& g) { return g[0].response >= strong_response; });
  std::stable_sort(groups.begin(), weak_begin, [](const Group& a, const Group& b) { return LargerScale(a[0], b[0]); });
  // Then the weak ones, strongest first.
  std::stable_sort(weak_begin, groups.end(), [](const Group& a, const Group& b) {
    if (a[0].response != b[0].response) return a[0].response > b[0].response;
    return LargerScale(a[0], b[0]);
  });
  if (static_cast<int>(groups.size()) > options.max_num_features) groups.resize(options.max_num_features);
  std::vector<cv::KeyPoint> kept;
  for (const Group& g : groups) kept.insert(kept.end(), g.begin(), g.end());
  // Stored order: by scale, largest first (see sift.h).
  std::stable_sort(kept.begin(), kept.end(), LargerScale);
  return kept;
}

}  // namespace

Descriptors RootSiftToUint8(const Eigen::Matrix<float, Eigen::Dynamic, 128, Eigen::RowMajor>& sift) {
  Descriptors out(sift.rows(), 128);
  for (Eigen::Index r = 0; r < sift.rows(); ++r) {
    const float l1 = sift.row(r).cwiseAbs().sum();
    for (int c = 0; c < 128; ++c) {
      const float v = l1 > 0 ? std::sqrt(std::abs(sift(r, c)) / l1) : 0.0f;
      out(r, c) = static_cast<uint8_t>(std::min(255.0f, std::round(512.0f * v)));
    }
  }
  return out;
}

SiftFeatures ExtractSift(const GrayImage& image, const SiftOptions& options) {
  options.Check();
  PSFM_CHECK(image.width > 0 && image.height > 0 &&
             image.pixels.size() == static_cast<size_t>(image.width) * image.height);
  const cv::Mat full(image.height, image.width, CV_8UC1, const_cast<uint8_t*>(image.pixels.data()));
  cv::Mat work = full;
  double sx = 1.0, sy = 1.0;  // work-image pixels per full-image pixel
  const int max_side = std::max(image.width, image.height);
  if (max_side > options.max_image_size) {
    const double s = static_cast<double>(options.max_image_size) / max_side;
    const int w = std::max(1, static_cast<int>(std::lround(image.width * s)));
    const int h = std::max(1, static_cast<int>(std::lround(image.height * s)));
    cv::resize(full, work, cv::Size(w, h), 0, 0, cv::INTER_AREA);
    sx = static_cast<double>(w) / image.width;
    sy = static_cast<double>(h) / image.height;
  }
  // One detection at the lowest threshold; CapKeypoints separates strong from weak.
  cv::Ptr<cv::SIFT> sift = cv::SIFT::create(0, options.num_octave_layers, options.min_contrast_threshold,
                                            options.edge_threshold, options.sigma);
  std::vector<cv::KeyPoint> detected;
  sift->detect(work, detected);
  detected = CapKeypoints(std::move(detected), options);
  cv::Mat desc;
  if (!detected.empty()) sift->compute(work, detected, desc);
  // compute() may drop keypoints it cannot describe; it keeps the order of the rest.
  SiftFeatures features;
  features.keypoints.resize(detected.size());
  Eigen::Matrix<float, Eigen::Dynamic, 128, Eigen::RowMajor> raw(detected.size(), 128);
  for (size_t i = 0; i < detected.size(); ++i) {
    const cv::KeyPoint& kp = detected[i];
    Keypoint& k = features.keypoints[i];
    // OpenCV's position less its upscaling shift, then the pixel-centre mapping of the resize:
    // x_full = (x_work + 0.5) / sx - 0.5.
    k.x = static_cast<float>((kp.pt.x - kOpenCvSiftShiftPx + 0.5) / sx - 0.5);
    k.y = static_cast<float>((kp.pt.y - kOpenCvSiftShiftPx + 0.5) / sy - 0.5);
    k.scale = static_cast<float>(0.5 * kp.size / std::sqrt(sx * sy));  // OpenCV size = 2 sigma
    k.orientation = static_cast<float>(kp.angle * M_PI / 180.0);
    for (int c = 0; c < 128; ++c) raw(i, c) = desc.at<float>(static_cast<int>(i), c);
  }
  features.descriptors = RootSiftToUint8(raw);
  return features;
}

}  // namespace psfm
