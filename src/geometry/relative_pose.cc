#include "geometry/relative_pose.h"

#include <algorithm>

#include <ceres/ceres.h>

#include "core/check.h"
#include "geometry/essential.h"
#include "geometry/opengv_adapter.h"
#include "geometry/pose_refinement.h"

namespace psfm {
namespace {

// RANSAC estimator: 5-point essentials (8-point when refitting on > 8 inliers), each turned
// into the cam2_from_cam1 pose that puts the sample in front of both cameras.
struct RelativePoseEstimator {
  using Model = Rigid3d;
  static constexpr size_t kMinNumSamples = 5;

  const std::vector<Eigen::Vector3d>& bearings1;
  const std::vector<Eigen::Vector3d>& bearings2;

  size_t NumData() const { return bearings1.size(); }

  std::vector<Model> Estimate(const std::vector<size_t>& sample) const {
    std::vector<Eigen::Matrix3d> essentials;
    if (sample.size() >= 8) {
      if (auto E = EightPointEssential(bearings1, bearings2, sample)) essentials.push_back(*E);
    } else {
      const std::vector<size_t> five(sample.begin(), sample.begin() + kMinNumSamples);
      essentials = FivePointEssentials(bearings1, bearings2, five);
    }
    // Minimal samples must be entirely in front; a refit needs a majority.
    const size_t min_in_front = sample.size() == kMinNumSamples ? sample.size() : sample.size() / 2 + 1;
    std::vector<Model> models;
    for (const Eigen::Matrix3d& E : essentials)
      if (auto pose = PoseFromEssential(E, bearings1, bearings2, sample, min_in_front)) models.push_back(*pose);
    return models;
  }

  void Residuals(const Model& model, std::vector<double>* squared_residuals) const {
    const Eigen::Matrix3d E = EssentialFromPose(model);
    squared_residuals->resize(bearings1.size());
    for (size_t i = 0; i < bearings1.size(); ++i)
      (*squared_residuals)[i] = SquaredSampsonAngularError(E, bearings1[i], bearings2[i]);
  }
};

// Sampson-like angular residual (radians) of one correspondence; parameters are the rotation
// quaternion (Eigen x, y, z, w storage) and the unit translation of cam2_from_cam1.
struct SampsonAngularCost {
  SampsonAngularCost(const Eigen::Vector3d& b1, const Eigen::Vector3d& b2) : b1_(b1), b2_(b2) {}

  template <typename T>
  bool operator()(const T* const quat_xyzw, const T* const translation, T* residual) const {
    const Eigen::Map<const Eigen::Quaternion<T>> q(quat_xyzw);
    const Eigen::Matrix<T, 3, 1> t(translation[0], translation[1], translation[2]);
    const Eigen::Matrix<T, 3, 1> b1 = b1_.cast<T>();
    const Eigen::Matrix<T, 3, 1> b2 = b2_.cast<T>();
    // E b1 = t x (R b1); E^T b2 = R^T (b2 x t).
    const Eigen::Matrix<T, 3, 1> Eb1 = t.cross(q * b1);
    const Eigen::Matrix<T, 3, 1> Etb2 = q.conjugate() * b2.cross(t);
    const T e = b2.dot(Eb1);
    residual[0] = e / ceres::sqrt(Eb1.squaredNorm() + Etb2.squaredNorm() + T(1e-300));
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Vector3d& b1, const Eigen::Vector3d& b2) {
    return new ceres::AutoDiffCostFunction<SampsonAngularCost, 1, 4, 3>(new SampsonAngularCost(b1, b2));
  }

 private:
  Eigen::Vector3d b1_, b2_;
};

// Minimizes the Cauchy-robustified Sampson angular error over the inliers, on the manifold
// SO(3) x S^2 (the translation keeps unit norm).
Rigid3d RefineRelativePose(const Rigid3d& initial, const std::vector<Eigen::Vector3d>& bearings1,
                           const std::vector<Eigen::Vector3d>& bearings2, const std::vector<char>& mask,
                           double loss_scale) {
  Eigen::Quaterniond q = initial.rotation.normalized();
  Eigen::Vector3d t = initial.translation.normalized();
  ceres::Problem problem;
  for (size_t i = 0; i < bearings1.size(); ++i) {
    if (!mask[i]) continue;
    problem.AddResidualBlock(SampsonAngularCost::Create(bearings1[i], bearings2[i]),
                             new ceres::CauchyLoss(loss_scale), q.coeffs().data(), t.data());
  }
  if (problem.NumResidualBlocks() == 0) return initial;
  problem.SetManifold(q.coeffs().data(), new ceres::EigenQuaternionManifold);
  problem.SetManifold(t.data(), new ceres::SphereManifold<3>);
  SolveSmallPoseProblem(&problem);  // a non-usable solution is caught by the inlier recount
  return RefinedOrInitial(q, t, /*unit_translation=*/true, initial);
}

}  // namespace

RelativePoseReport EstimateRelativePose(const std::vector<Eigen::Vector3d>& bearings1,
                                        const std::vector<Eigen::Vector3d>& bearings2,
                                        const RansacOptions& options) {
  if (bearings1.size() != bearings2.size())
    throw InputError("EstimateRelativePose: bearings1 and bearings2 differ in size");
  RelativePoseReport report;
  const RelativePoseEstimator estimator{bearings1, bearings2};
  const RansacReport<Rigid3d> ransac = Ransac(options, estimator);
  report.num_iterations = ransac.num_iterations;
  report.inlier_mask.assign(bearings1.size(), 0);
  if (!ransac.success) return report;

  const Rigid3d refined = RefineRelativePose(ransac.model, bearings1, bearings2, ransac.inlier_mask, options.max_error);
  // Final inliers: epipolar error below the threshold and in front of both cameras.
  std::vector<double> residuals;
  estimator.Residuals(refined, &residuals);
  const double max_sq = options.max_error * options.max_error;
  size_t num_inliers = 0;
  for (size_t i = 0; i < bearings1.size(); ++i) {
    if (!(residuals[i] <= max_sq)) continue;
    const auto depths = MidpointDepths(refined, bearings1[i], bearings2[i]);
    if (!depths || (*depths)(0) <= 0 || (*depths)(1) <= 0) continue;
    report.inlier_mask[i] = 1;
    ++num_inliers;
  }
  if (num_inliers < std::max(options.min_num_inliers, RelativePoseEstimator::kMinNumSamples + 1)) return report;
  report.success = true;
  report.cam2_from_cam1 = refined;
  report.num_inliers = num_inliers;
  return report;
}

}  // namespace psfm
