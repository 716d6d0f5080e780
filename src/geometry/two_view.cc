#include "geometry/two_view.h"

#include "core/check.h"
#include "geometry/essential.h"
#include "geometry/opencv_adapter.h"
#include "geometry/pixel_threshold.h"
#include "geometry/relative_pose.h"

namespace psfm {
std::vector<Eigen::Vector2d> UndistortedPixels(const Camera& camera, const std::vector<Eigen::Vector2d>& pixels) {
  std::vector<Eigen::Vector2d> out;
  out.reserve(pixels.size());
  for (const auto& px : pixels) {
    const Eigen::Vector2d n = camera.HasDistortion() ? ImageToNormalized(camera, px)
                                                      : Eigen::Vector2d((px.x() - camera.cx()) / camera.fx(),
                                                                        (px.y() - camera.cy()) / camera.fy());
    out.emplace_back(camera.fx() * n.x() + camera.cx(), camera.fy() * n.y() + camera.cy());
  }
  return out;
}

Eigen::Matrix3d FundamentalFromEssential(const Camera& camera1, const Camera& camera2, const Eigen::Matrix3d& E) {
  const auto k_inverse = [](const Camera& c) {
    Eigen::Matrix3d k = Eigen::Matrix3d::Identity();
    k << c.fx(), 0, c.cx(), 0, c.fy(), c.cy(), 0, 0, 1;
    return Eigen::Matrix3d(k.inverse());
  };
  return k_inverse(camera2).transpose() * E * k_inverse(camera1);
}

namespace {

std::vector<int> MaskToIndices(const std::vector<char>& mask) {
  std::vector<int> indices;
  for (size_t i = 0; i < mask.size(); ++i)
    if (mask[i]) indices.push_back(static_cast<int>(i));
  return indices;
}

bool HasValidIntrinsics(const Camera& c) { return c.fx() > 0 && c.fy() > 0; }

}  // namespace

void TwoViewOptions::Check() const {
  if (!(max_error_px > 0)) throw InputError("TwoViewOptions.max_error_px must be > 0");
  if (min_num_inliers < 5) throw InputError("TwoViewOptions.min_num_inliers must be >= 5");
  if (!(confidence > 0 && confidence < 1)) throw InputError("TwoViewOptions.confidence must be in (0, 1)");
  if (max_iterations < 1) throw InputError("TwoViewOptions.max_iterations must be >= 1");
  if (!(min_e_f_inlier_ratio >= 0 && min_e_f_inlier_ratio <= 1))
    throw InputError("TwoViewOptions.min_e_f_inlier_ratio must be in [0, 1]");
  if (!(max_h_inlier_ratio > 0)) throw InputError("TwoViewOptions.max_h_inlier_ratio must be > 0");
}

TwoViewGeometry VerifyTwoView(const Camera& camera1, const Camera& camera2,
                              const std::vector<Eigen::Vector2d>& points1,
                              const std::vector<Eigen::Vector2d>& points2, const TwoViewOptions& options) {
  options.Check();
  if (points1.size() != points2.size()) throw InputError("VerifyTwoView: points1 and points2 differ in size");
  const bool calibrated = HasValidIntrinsics(camera1) && HasValidIntrinsics(camera2);
  if (!calibrated) throw InputError("VerifyTwoView: camera focal lengths must be > 0");
  TwoViewGeometry geometry;
  geometry.config = TwoViewConfig::kDegenerate;
  const size_t min_inliers = static_cast<size_t>(options.min_num_inliers);
  if (points1.size() < std::max<size_t>(min_inliers, 8)) return geometry;

  const std::vector<Eigen::Vector2d> u1 = UndistortedPixels(camera1, points1), u2 = UndistortedPixels(camera2, points2);
  OpenCvRobustOptions cv_options;
  cv_options.max_error_px = options.max_error_px;
  cv_options.confidence = options.confidence;
  cv_options.max_iterations = options.max_iterations;
  cv_options.seed = DeriveSeed(options.seed, 1);
  const auto F = EstimateFundamentalUsac(u1, u2, cv_options);
  cv_options.seed = DeriveSeed(options.seed, 2);
  const auto H = EstimateHomographyUsac(u1, u2, cv_options);
  const size_t num_f = F ? F->num_inliers : 0;
  const size_t num_h = H ? H->num_inliers : 0;

  RelativePoseReport E;
  if (options.use_known_intrinsics) {
    std::vector<Eigen::Vector3d> b1, b2;
    b1.reserve(points1.size());
    b2.reserve(points2.size());
    for (size_t i = 0; i < points1.size(); ++i) {
      b1.push_back(ImageToBearing(camera1, points1[i]));
      b2.push_back(ImageToBearing(camera2, points2[i]));
    }
    RansacOptions ransac;
    ransac.max_error = PixelsToNormalized(options.max_error_px, camera1, camera2);
    ransac.confidence = options.confidence;
    ransac.max_iterations = options.max_iterations;
    ransac.min_iterations = std::min(ransac.min_iterations, options.max_iterations);
    ransac.seed = DeriveSeed(options.seed, 0);
    ransac.min_num_inliers = min_inliers;
    E = EstimateRelativePose(b1, b2, ransac);
  }
  const size_t num_e = E.success ? E.num_inliers : 0;

  const bool e_ok = num_e >= min_inliers && num_e >= options.min_e_f_inlier_ratio * num_f;
  if (e_ok) {
    geometry.config = num_h > options.max_h_inlier_ratio * num_e ? TwoViewConfig::kPlanarOrPanoramic
                                                                  : TwoViewConfig::kCalibrated;
    geometry.inliers = MaskToIndices(E.inlier_mask);
    geometry.E = EssentialFromPose(E.cam2_from_cam1);
    geometry.cam2_from_cam1 = E.cam2_from_cam1;
  } else if (num_f >= min_inliers) {
    geometry.config = num_h > options.max_h_inlier_ratio * num_f ? TwoViewConfig::kPlanarOrPanoramic
                                                                  : TwoViewConfig::kUncalibrated;
    geometry.inliers = MaskToIndices(F->inlier_mask);
  } else if (num_h >= min_inliers) {
    geometry.config = TwoViewConfig::kPlanar;
    geometry.inliers = MaskToIndices(H->inlier_mask);
  } else {
    return geometry;  // kDegenerate
  }
  if (F) geometry.F = F->matrix;
  if (H) geometry.H = H->matrix;
  return geometry;
}

}  // namespace psfm
