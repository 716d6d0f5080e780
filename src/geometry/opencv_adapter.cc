#include "geometry/opencv_adapter.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "core/random.h"

namespace psfm {
namespace {

std::vector<cv::Point2d> ToCv(const std::vector<Eigen::Vector2d>& points) {
  std::vector<cv::Point2d> out;
  out.reserve(points.size());
  for (const auto& p : points) out.emplace_back(p.x(), p.y());
  return out;
}

cv::UsacParams MakeParams(const OpenCvRobustOptions& options) {
  cv::UsacParams params;
  params.threshold = options.max_error_px;
  params.confidence = options.confidence;
  params.maxIterations = options.max_iterations;
  params.isParallel = false;
  params.randomGeneratorState = static_cast<int>(DeriveSeed(options.seed, 0) & 0x7fffffff);
  params.sampler = cv::SAMPLING_UNIFORM;
  params.score = cv::SCORE_METHOD_MSAC;
  params.loMethod = cv::LOCAL_OPTIM_INNER_LO;
  return params;
}

std::optional<RobustMatrixResult> ToResult(const cv::Mat& M, const cv::Mat& mask, size_t n) {
  if (M.rows != 3 || M.cols != 3 || mask.total() != n) return std::nullopt;
  RobustMatrixResult result;
  cv::Mat M64;
  M.convertTo(M64, CV_64F);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) result.matrix(r, c) = M64.at<double>(r, c);
  if (!result.matrix.allFinite()) return std::nullopt;
  result.inlier_mask.assign(n, 0);
  const cv::Mat mask8 = mask.reshape(1, static_cast<int>(n));
  for (size_t i = 0; i < n; ++i) {
    result.inlier_mask[i] = mask8.at<uchar>(static_cast<int>(i)) ? 1 : 0;
    result.num_inliers += result.inlier_mask[i];
  }
  return result;
}

}  // namespace

std::optional<RobustMatrixResult> EstimateFundamentalUsac(const std::vector<Eigen::Vector2d>& points1,
                                                          const std::vector<Eigen::Vector2d>& points2,
                                                          const OpenCvRobustOptions& options) {
  if (points1.size() != points2.size() || points1.size() < 8) return std::nullopt;
  cv::Mat mask;
  cv::Mat F;
  try {
    F = cv::findFundamentalMat(ToCv(points1), ToCv(points2), mask, MakeParams(options));
  } catch (const cv::Exception&) {
    return std::nullopt;  // OpenCV rejects degenerate configurations by throwing
  }
  return ToResult(F, mask, points1.size());
}

std::optional<RobustMatrixResult> EstimateHomographyUsac(const std::vector<Eigen::Vector2d>& points1,
                                                         const std::vector<Eigen::Vector2d>& points2,
                                                         const OpenCvRobustOptions& options) {
  if (points1.size() != points2.size() || points1.size() < 4) return std::nullopt;
  cv::Mat mask;
  cv::Mat H;
  try {
    H = cv::findHomography(ToCv(points1), ToCv(points2), mask, MakeParams(options));
  } catch (const cv::Exception&) {
    return std::nullopt;
  }
  return ToResult(H, mask, points1.size());
}

}  // namespace psfm
