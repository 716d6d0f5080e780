#include "geometry/absolute_pose.h"

#include <cmath>

#include <algorithm>

#include <ceres/ceres.h>

#include <Eigen/Eigenvalues>

#include "core/check.h"
#include "geometry/opengv_adapter.h"
#include "geometry/pose_refinement.h"

namespace psfm {
namespace {

// Squared angle (radians^2) between an observed bearing and the direction to a camera-frame
// point; points behind the camera get angles above 90 degrees, so they are never inliers.
double SquaredAngle(const Eigen::Vector3d& bearing, const Eigen::Vector3d& point_in_cam) {
  const double angle = std::atan2(bearing.cross(point_in_cam).norm(), bearing.dot(point_in_cam));
  return angle * angle;
}

// RANSAC estimator: P3P on minimal samples, EPnP when refitting on >= 6 inliers.
struct AbsolutePoseEstimator {
  using Model = Rigid3d;
  static constexpr size_t kMinNumSamples = 3;

  const std::vector<Eigen::Vector3d>& bearings;
  const std::vector<Eigen::Vector3d>& points_world;

  size_t NumData() const { return bearings.size(); }

  std::vector<Model> Estimate(const std::vector<size_t>& sample) const {
    if (sample.size() >= 6) {
      if (auto pose = EPnP(bearings, points_world, sample)) return {*pose};
      return {};
    }
    const std::vector<size_t> three(sample.begin(), sample.begin() + kMinNumSamples);
    return P3PKneip(bearings, points_world, three);
  }

  void Residuals(const Model& model, std::vector<double>* squared_residuals) const {
    squared_residuals->resize(bearings.size());
    const Eigen::Matrix3d R = model.rotation.toRotationMatrix();
    for (size_t i = 0; i < bearings.size(); ++i)
      (*squared_residuals)[i] = SquaredAngle(bearings[i], R * points_world[i] + model.translation);
  }
};

// Chordal angular residual |p_cam / |p_cam| - bearing| (about the angle in radians, for small
// angles). Parameters: quaternion (Eigen x, y, z, w storage) and translation of cam_from_world.
struct BearingChordCost {
  BearingChordCost(const Eigen::Vector3d& bearing, const Eigen::Vector3d& point) : bearing_(bearing), point_(point) {}

  template <typename T>
  bool operator()(const T* const quat_xyzw, const T* const translation, T* residual) const {
    const Eigen::Map<const Eigen::Quaternion<T>> q(quat_xyzw);
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> t(translation);
    const Eigen::Matrix<T, 3, 1> p = q * point_.cast<T>() + t;
    const T norm = p.norm();
    if (!(norm > T(0))) return false;
    for (int k = 0; k < 3; ++k) residual[k] = p[k] / norm - T(bearing_[k]);
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Vector3d& bearing, const Eigen::Vector3d& point) {
    return new ceres::AutoDiffCostFunction<BearingChordCost, 3, 4, 3>(new BearingChordCost(bearing, point));
  }

 private:
  Eigen::Vector3d bearing_, point_;
};

// True when the points span at least a plane: the second singular value of the centred
// points is not negligible against the first (collinear points leave the rotation about the
// line undetermined).
bool SpansPlane(const std::vector<Eigen::Vector3d>& points) {
  if (points.size() < 3) return false;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : points) mean += p;
  mean /= static_cast<double>(points.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : points) cov += (p - mean) * (p - mean).transpose();
  const Eigen::Vector3d eig = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov).eigenvalues();  // ascending
  return eig(2) > 0 && eig(1) > 1e-12 * eig(2);
}

}  // namespace

Rigid3d RefineAbsolutePose(const Rigid3d& initial, const std::vector<Eigen::Vector3d>& bearings,
                           const std::vector<Eigen::Vector3d>& points_world, double loss_scale) {
  if (bearings.size() != points_world.size())
    throw InputError("RefineAbsolutePose: bearings and points_world differ in size");
  if (!(loss_scale > 0)) throw InputError("RefineAbsolutePose: loss_scale must be > 0");
  if (bearings.size() < 3) return initial;
  Eigen::Quaterniond q = initial.rotation.normalized();
  Eigen::Vector3d t = initial.translation;
  ceres::Problem problem;
  for (size_t i = 0; i < bearings.size(); ++i)
    problem.AddResidualBlock(BearingChordCost::Create(bearings[i], points_world[i]), new ceres::CauchyLoss(loss_scale),
                             q.coeffs().data(), t.data());
  problem.SetManifold(q.coeffs().data(), new ceres::EigenQuaternionManifold);
  if (!SolveSmallPoseProblem(&problem)) return initial;
  return RefinedOrInitial(q, t, /*unit_translation=*/false, initial);
}

AbsolutePoseReport EstimateAbsolutePose(const std::vector<Eigen::Vector3d>& bearings,
                                        const std::vector<Eigen::Vector3d>& points_world,
                                        const RansacOptions& options) {
  if (bearings.size() != points_world.size())
    throw InputError("EstimateAbsolutePose: bearings and points_world differ in size");
  AbsolutePoseReport report;
  const AbsolutePoseEstimator estimator{bearings, points_world};
  const RansacReport<Rigid3d> ransac = Ransac(options, estimator);
  report.num_iterations = ransac.num_iterations;
  report.inlier_mask.assign(bearings.size(), 0);
  if (!ransac.success) return report;

  std::vector<Eigen::Vector3d> inlier_bearings, inlier_points;
  for (size_t i = 0; i < bearings.size(); ++i) {
    if (!ransac.inlier_mask[i]) continue;
    inlier_bearings.push_back(bearings[i]);
    inlier_points.push_back(points_world[i]);
  }
  if (!SpansPlane(inlier_points)) return report;
  const Rigid3d refined = RefineAbsolutePose(ransac.model, inlier_bearings, inlier_points, options.max_error);
  std::vector<double> residuals;
  estimator.Residuals(refined, &residuals);
  const double max_sq = options.max_error * options.max_error;
  size_t num_inliers = 0;
  for (size_t i = 0; i < bearings.size(); ++i) {
    report.inlier_mask[i] = residuals[i] <= max_sq ? 1 : 0;
    num_inliers += report.inlier_mask[i];
  }
  if (num_inliers < std::max(options.min_num_inliers, AbsolutePoseEstimator::kMinNumSamples + 1)) return report;
  report.success = true;
  report.cam_from_world = refined;
  report.num_inliers = num_inliers;
  return report;
}

}  // namespace psfm
