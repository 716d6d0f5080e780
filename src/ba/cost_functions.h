// Ceres cost functors (Ceres `snavely_reprojection_error.h` style: templated operator() and a
// static Create()). All use BrownProject of geometry/camera.h, the one camera implementation.
#pragma once

#include <ceres/autodiff_cost_function.h>
#include <ceres/rotation.h>

#include <Eigen/Core>

#include "geometry/camera.h"

namespace psfm {

// Reprojection residual (pixels) of a world point in a camera with pose cam_from_world.
// Parameter blocks: quaternion (Eigen order x, y, z, w: use ceres::EigenQuaternionManifold),
// translation (3), point (3), camera params (kNumBrownParams, usually constant).
// fy_over_fx > 0 ties fy to fx (fy = fx * fy_over_fx, the params' fy is ignored): one focal
// length is refined and the aspect ratio of the prior is kept (self-calibration).
struct ReprojectionErrorCost {
  explicit ReprojectionErrorCost(const Eigen::Vector2d& observed, double fy_over_fx = 0)
      : observed_(observed), fy_over_fx_(fy_over_fx) {}

  template <typename T>
  bool operator()(const T* const quat_xyzw, const T* const translation, const T* const point,
                  const T* const camera_params, T* residual) const {
    // Ceres rotation helpers take (w, x, y, z); reorder from Eigen's storage.
    const T q_wxyz[4] = {quat_xyzw[3], quat_xyzw[0], quat_xyzw[1], quat_xyzw[2]};
    T p_cam[3];
    ceres::UnitQuaternionRotatePoint(q_wxyz, point, p_cam);
    p_cam[0] += translation[0];
    p_cam[1] += translation[1];
    p_cam[2] += translation[2];
    T pixel[2];
    ProjectTied(camera_params, fy_over_fx_, p_cam, pixel);
    residual[0] = pixel[0] - T(observed_.x());
    residual[1] = pixel[1] - T(observed_.y());
    return true;
  }

  // BrownProjectUnchecked with fy = fx * fy_over_fx when fy_over_fx > 0.
  template <typename T>
  static void ProjectTied(const T* camera_params, double fy_over_fx, const T* p_cam, T* pixel) {
    if (fy_over_fx > 0) {
      T params[kNumBrownParams];
      for (int i = 0; i < kNumBrownParams; ++i) params[i] = camera_params[i];
      params[kFy] = camera_params[kFx] * T(fy_over_fx);
      BrownProjectUnchecked(params, p_cam, pixel);
    } else {
      BrownProjectUnchecked(camera_params, p_cam, pixel);
    }
  }

  static ceres::CostFunction* Create(const Eigen::Vector2d& observed, double fy_over_fx = 0) {
    return new ceres::AutoDiffCostFunction<ReprojectionErrorCost, 2, 4, 3, 3, kNumBrownParams>(
        new ReprojectionErrorCost(observed, fy_over_fx));
  }

 private:
  Eigen::Vector2d observed_;
  double fy_over_fx_;
};

// Same residual with the pose held constant (cheaper: no pose Jacobian). Parameter blocks:
// point (3), camera params. fy_over_fx as for ReprojectionErrorCost.
struct ReprojectionErrorConstantPoseCost {
  ReprojectionErrorConstantPoseCost(const Eigen::Quaterniond& rotation, const Eigen::Vector3d& translation,
                                    const Eigen::Vector2d& observed, double fy_over_fx = 0)
      : rotation_(rotation), translation_(translation), observed_(observed), fy_over_fx_(fy_over_fx) {}

  template <typename T>
  bool operator()(const T* const point, const T* const camera_params, T* residual) const {
    const Eigen::Matrix<T, 3, 1> p(point[0], point[1], point[2]);
    const Eigen::Matrix<T, 3, 1> p_cam = rotation_.cast<T>() * p + translation_.cast<T>();
    T pixel[2];
    ReprojectionErrorCost::ProjectTied(camera_params, fy_over_fx_, p_cam.data(), pixel);
    residual[0] = pixel[0] - T(observed_.x());
    residual[1] = pixel[1] - T(observed_.y());
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Quaterniond& rotation, const Eigen::Vector3d& translation,
                                     const Eigen::Vector2d& observed, double fy_over_fx = 0) {
    return new ceres::AutoDiffCostFunction<ReprojectionErrorConstantPoseCost, 2, 3, kNumBrownParams>(
        new ReprojectionErrorConstantPoseCost(rotation, translation, observed, fy_over_fx));
  }

 private:
  Eigen::Quaterniond rotation_;
  Eigen::Vector3d translation_;
  Eigen::Vector2d observed_;
  double fy_over_fx_;
};

// ReprojectionErrorCost with the intrinsics held inside the functor (fixed-intrinsics BA, the
// default): autodiff then differentiates 10 instead of 19 parameters, about twice as fast.
// Parameter blocks: quaternion (x, y, z, w), translation (3), point (3).
struct ReprojectionErrorFixedCameraCost {
  ReprojectionErrorFixedCameraCost(const double* camera_params, const Eigen::Vector2d& observed)
      : observed_(observed) {
    for (int i = 0; i < kNumBrownParams; ++i) params_[i] = camera_params[i];
  }

  template <typename T>
  bool operator()(const T* const quat_xyzw, const T* const translation, const T* const point, T* residual) const {
    T params[kNumBrownParams];
    for (int i = 0; i < kNumBrownParams; ++i) params[i] = T(params_[i]);
    return ReprojectionErrorCost(observed_)(quat_xyzw, translation, point, params, residual);
  }

  static ceres::CostFunction* Create(const double* camera_params, const Eigen::Vector2d& observed) {
    return new ceres::AutoDiffCostFunction<ReprojectionErrorFixedCameraCost, 2, 4, 3, 3>(
        new ReprojectionErrorFixedCameraCost(camera_params, observed));
  }

 private:
  double params_[kNumBrownParams];
  Eigen::Vector2d observed_;
};

// ReprojectionErrorConstantPoseCost with fixed intrinsics. Parameter block: point (3).
struct ReprojectionErrorConstantPoseFixedCameraCost {
  ReprojectionErrorConstantPoseFixedCameraCost(const Eigen::Quaterniond& rotation, const Eigen::Vector3d& translation,
                                               const double* camera_params, const Eigen::Vector2d& observed)
      : cost_(rotation, translation, observed) {
    for (int i = 0; i < kNumBrownParams; ++i) params_[i] = camera_params[i];
  }

  template <typename T>
  bool operator()(const T* const point, T* residual) const {
    T params[kNumBrownParams];
    for (int i = 0; i < kNumBrownParams; ++i) params[i] = T(params_[i]);
    return cost_(point, params, residual);
  }

  static ceres::CostFunction* Create(const Eigen::Quaterniond& rotation, const Eigen::Vector3d& translation,
                                     const double* camera_params, const Eigen::Vector2d& observed) {
    return new ceres::AutoDiffCostFunction<ReprojectionErrorConstantPoseFixedCameraCost, 2, 3>(
        new ReprojectionErrorConstantPoseFixedCameraCost(rotation, translation, camera_params, observed));
  }

 private:
  ReprojectionErrorConstantPoseCost cost_;
  double params_[kNumBrownParams];
};

// Position prior: residual = (point - target) / sigma per axis (GCP control points).
// Parameter block: point (3).
struct PositionPriorCost {
  PositionPriorCost(const Eigen::Vector3d& target, const Eigen::Vector3d& sigma) : target_(target), sigma_(sigma) {}

  template <typename T>
  bool operator()(const T* const point, T* residual) const {
    for (int i = 0; i < 3; ++i) residual[i] = (point[i] - T(target_[i])) / T(sigma_[i]);
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Vector3d& target, const Eigen::Vector3d& sigma) {
    return new ceres::AutoDiffCostFunction<PositionPriorCost, 3, 3>(new PositionPriorCost(target, sigma));
  }

 private:
  Eigen::Vector3d target_;
  Eigen::Vector3d sigma_;
};

// Camera-centre prior: residual = (C - C_prior) / sigma, C = -R^T t (metres / metres).
// Parameter blocks: quaternion (Eigen order x, y, z, w), translation (3).
struct CameraCenterPriorCost {
  CameraCenterPriorCost(const Eigen::Vector3d& center, const Eigen::Vector3d& sigma) : center_(center), sigma_(sigma) {}

  template <typename T>
  bool operator()(const T* const quat_xyzw, const T* const translation, T* residual) const {
    const T inverse_wxyz[4] = {quat_xyzw[3], -quat_xyzw[0], -quat_xyzw[1], -quat_xyzw[2]};
    T rotated[3];
    ceres::UnitQuaternionRotatePoint(inverse_wxyz, translation, rotated);
    for (int i = 0; i < 3; ++i) residual[i] = (-rotated[i] - T(center_[i])) / T(sigma_[i]);
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Vector3d& center, const Eigen::Vector3d& sigma) {
    return new ceres::AutoDiffCostFunction<CameraCenterPriorCost, 3, 4, 3>(new CameraCenterPriorCost(center, sigma));
  }

 private:
  Eigen::Vector3d center_;
  Eigen::Vector3d sigma_;
};

}  // namespace psfm
