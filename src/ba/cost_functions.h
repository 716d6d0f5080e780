// Ceres cost functors (Ceres `snavely_reprojection_error.h` style: templated operator() and a
// static Create()). All use BrownProject of geometry/camera.h, the one camera implementation.
#pragma once

#include <ceres/autodiff_cost_function.h>
#include <ceres/rotation.h>
#include <ceres/sized_cost_function.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "geometry/camera.h"

namespace psfm {

// A camera pose as one parameter block: the cam_from_world quaternion in Eigen order (x, y, z,
// w) followed by the translation (PoseManifold in bundle_adjustment.cc: tangent size 6). One
// block per camera instead of two gives Ceres a quarter of the camera-pair blocks in the
// Schur complement and one block fewer per residual.
constexpr int kPoseSize = 7;

// Reprojection residual (pixels) of a world point in a camera with pose cam_from_world.
// Parameter blocks: pose (kPoseSize), point (3), camera params (kNumBrownParams, usually constant).
// fy_over_fx > 0 ties fy to fx (fy = fx * fy_over_fx, the params' fy is ignored): one focal
// length is refined and the aspect ratio of the prior is kept (self-calibration).
struct ReprojectionErrorCost {
  explicit ReprojectionErrorCost(const Eigen::Vector2d& observed, double fy_over_fx = 0)
      : observed_(observed), fy_over_fx_(fy_over_fx) {}

  template <typename T>
  bool operator()(const T* const pose, const T* const point, const T* const camera_params, T* residual) const {
    // Ceres rotation helpers take (w, x, y, z); reorder from Eigen's storage.
    const T q_wxyz[4] = {pose[3], pose[0], pose[1], pose[2]};
    const T* const translation = pose + 4;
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
    return new ceres::AutoDiffCostFunction<ReprojectionErrorCost, 2, kPoseSize, 3, kNumBrownParams>(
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
// Parameter blocks: pose (kPoseSize), point (3).
struct ReprojectionErrorFixedCameraCost {
  ReprojectionErrorFixedCameraCost(const double* camera_params, const Eigen::Vector2d& observed)
      : observed_(observed) {
    for (int i = 0; i < kNumBrownParams; ++i) params_[i] = camera_params[i];
  }

  template <typename T>
  bool operator()(const T* const pose, const T* const point, T* residual) const {
    T params[kNumBrownParams];
    for (int i = 0; i < kNumBrownParams; ++i) params[i] = T(params_[i]);
    return ReprojectionErrorCost(observed_)(pose, point, params, residual);
  }

  static ceres::CostFunction* Create(const double* camera_params, const Eigen::Vector2d& observed) {
    return new ceres::AutoDiffCostFunction<ReprojectionErrorFixedCameraCost, 2, kPoseSize, 3>(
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

// Pixel of a camera-frame point under fixed Brown intrinsics (BrownProjectUnchecked) and, when
// `jacobian` is not null, its 2x3 row-major derivative with respect to the point.
inline void BrownProjectWithJacobian(const double* params, const double* p, double* pixel, double* jacobian) {
  const double inv_z = 1.0 / p[2];
  const double x = p[0] * inv_z, y = p[1] * inv_z;
  const double k1 = params[kK1], k2 = params[kK2], k3 = params[kK3], p1 = params[kP1], p2 = params[kP2];
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
  const double xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
  const double yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
  pixel[0] = params[kFx] * xd + params[kCx];
  pixel[1] = params[kFy] * yd + params[kCy];
  if (jacobian == nullptr) return;
  const double d_radial = k1 + r2 * (2.0 * k2 + 3.0 * k3 * r2);  // d radial / d r2
  // d(xd, yd) / d(x, y), scaled by the focal lengths.
  const double cross = 2.0 * x * y * d_radial + 2.0 * p1 * x + 2.0 * p2 * y;
  const double a = params[kFx] * (radial + 2.0 * x * x * d_radial + 2.0 * p1 * y + 6.0 * p2 * x);
  const double b = params[kFx] * cross;
  const double c = params[kFy] * cross;
  const double d = params[kFy] * (radial + 2.0 * y * y * d_radial + 6.0 * p1 * y + 2.0 * p2 * x);
  // d(x, y) / dp = [[1/z, 0, -x/z], [0, 1/z, -y/z]].
  jacobian[0] = a * inv_z;
  jacobian[1] = b * inv_z;
  jacobian[2] = -(a * x + b * y) * inv_z;
  jacobian[3] = c * inv_z;
  jacobian[4] = d * inv_z;
  jacobian[5] = -(c * x + d * y) * inv_z;
}

// ReprojectionErrorFixedCameraCost with analytic derivatives (same parameter blocks and
// residual; the Jacobians equal the automatic ones to rounding, see bundle_adjustment_test).
// The rotation is ceres::UnitQuaternionRotatePoint's formula, p' = p + w uv + v x uv with
// uv = 2 v x p, differentiated as written (so also off the unit sphere, as autodiff does).
// About 3x cheaper to evaluate than the 10-dimensional jets; it is the BA's most frequent
// residual (fixed intrinsics, the default).
class AnalyticFixedCameraCost : public ceres::SizedCostFunction<2, kPoseSize, 3> {
 public:
  AnalyticFixedCameraCost(const double* camera_params, const Eigen::Vector2d& observed) : observed_(observed) {
    for (int i = 0; i < kNumBrownParams; ++i) params_[i] = camera_params[i];
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const double* q = parameters[0];  // x, y, z, w
    const double* t = parameters[0] + 4;
    const double* X = parameters[1];
    const double w = q[3];
    const Eigen::Vector3d v(q[0], q[1], q[2]);
    const Eigen::Vector3d P(X[0], X[1], X[2]);
    const Eigen::Vector3d uv = 2.0 * v.cross(P);
    const Eigen::Vector3d p_cam = P + w * uv + v.cross(uv) + Eigen::Vector3d(t[0], t[1], t[2]);
    double pixel[2];
    double J[6];
    const bool want = jacobians != nullptr && (jacobians[0] || jacobians[1]);
    BrownProjectWithJacobian(params_, p_cam.data(), pixel, want ? J : nullptr);
    residuals[0] = pixel[0] - observed_.x();
    residuals[1] = pixel[1] - observed_.y();
    if (!want) return true;
    const Eigen::Map<const Eigen::Matrix<double, 2, 3, Eigen::RowMajor>> Jp(J);
    if (jacobians[0]) {
      // d p' / d v = -2 w [P]x + 2 ((v . P) I + v P^T - 2 P v^T); d p' / d w = uv.
      Eigen::Matrix3d P_cross;
      P_cross << 0, -P.z(), P.y(), P.z(), 0, -P.x(), -P.y(), P.x(), 0;
      const Eigen::Matrix3d dv = -2.0 * w * P_cross +
                                 2.0 * (v.dot(P) * Eigen::Matrix3d::Identity() + v * P.transpose() - 2.0 * P * v.transpose());
      Eigen::Map<Eigen::Matrix<double, 2, kPoseSize, Eigen::RowMajor>> Jpose(jacobians[0]);
      Jpose.leftCols<3>() = Jp * dv;
      Jpose.col(3) = Jp * uv;
      Jpose.rightCols<3>() = Jp;  // d p' / d t = I
    }
    if (jacobians[1]) {
      // d p' / d P = I + 2 w [v]x + 2 (v v^T - |v|^2 I): the rotation matrix of a unit q.
      Eigen::Matrix3d v_cross;
      v_cross << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
      const Eigen::Matrix3d dP = Eigen::Matrix3d::Identity() * (1.0 - 2.0 * v.squaredNorm()) + 2.0 * w * v_cross +
                                 2.0 * v * v.transpose();
      Eigen::Map<Eigen::Matrix<double, 2, 3, Eigen::RowMajor>> JX(jacobians[1]);
      JX = Jp * dP;
    }
    return true;
  }

 private:
  double params_[kNumBrownParams];
  Eigen::Vector2d observed_;
};

// ReprojectionErrorConstantPoseFixedCameraCost with analytic derivatives. Parameter block:
// point (3).
class AnalyticConstantPoseFixedCameraCost : public ceres::SizedCostFunction<2, 3> {
 public:
  AnalyticConstantPoseFixedCameraCost(const Eigen::Quaterniond& rotation, const Eigen::Vector3d& translation,
                                      const double* camera_params, const Eigen::Vector2d& observed)
      : rotation_(rotation.toRotationMatrix()), translation_(translation), observed_(observed) {
    for (int i = 0; i < kNumBrownParams; ++i) params_[i] = camera_params[i];
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const Eigen::Vector3d p_cam =
        rotation_ * Eigen::Vector3d(parameters[0][0], parameters[0][1], parameters[0][2]) + translation_;
    double pixel[2];
    double J[6];
    const bool want = jacobians != nullptr && jacobians[0] != nullptr;
    BrownProjectWithJacobian(params_, p_cam.data(), pixel, want ? J : nullptr);
    residuals[0] = pixel[0] - observed_.x();
    residuals[1] = pixel[1] - observed_.y();
    if (want) {
      Eigen::Map<Eigen::Matrix<double, 2, 3, Eigen::RowMajor>> JX(jacobians[0]);
      JX = Eigen::Map<const Eigen::Matrix<double, 2, 3, Eigen::RowMajor>>(J) * rotation_;
    }
    return true;
  }

 private:
  Eigen::Matrix3d rotation_;
  Eigen::Vector3d translation_;
  Eigen::Vector2d observed_;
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
// Parameter block: pose (kPoseSize).
struct CameraCenterPriorCost {
  CameraCenterPriorCost(const Eigen::Vector3d& center, const Eigen::Vector3d& sigma) : center_(center), sigma_(sigma) {}

  template <typename T>
  bool operator()(const T* const pose, T* residual) const {
    const T inverse_wxyz[4] = {pose[3], -pose[0], -pose[1], -pose[2]};
    T rotated[3];
    ceres::UnitQuaternionRotatePoint(inverse_wxyz, pose + 4, rotated);
    for (int i = 0; i < 3; ++i) residual[i] = (-rotated[i] - T(center_[i])) / T(sigma_[i]);
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Vector3d& center, const Eigen::Vector3d& sigma) {
    return new ceres::AutoDiffCostFunction<CameraCenterPriorCost, 3, kPoseSize>(new CameraCenterPriorCost(center, sigma));
  }

 private:
  Eigen::Vector3d center_;
  Eigen::Vector3d sigma_;
};

}  // namespace psfm
