#include "ba/absolute_ba.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <cmath>
#include <map>
#include <memory>
#include <set>

#include "ba/cost_functions.h"
#include "core/check.h"
#include "core/timer.h"

namespace psfm {
namespace {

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

ceres::LossFunction* MakeLoss(LossType type, double scale) {
  switch (type) {
    case LossType::kHuber: return new ceres::HuberLoss(scale);
    case LossType::kCauchy: return new ceres::CauchyLoss(scale);
    case LossType::kTrivial: break;
  }
  return nullptr;
}

// Builds the problem; owns nothing of rec (parameter blocks point into it).
class AbsoluteProblem {
 public:
  AbsoluteProblem(const AbsoluteBundleAdjustmentOptions& options, Reconstruction* rec) : options_(options), rec_(rec) {
    ceres::Problem::Options problem_options;
    problem_options.loss_function_ownership = ceres::TAKE_OWNERSHIP;
    problem_ = std::make_unique<ceres::Problem>(problem_options);
  }

  void AddTiePoints() {
    for (auto& [id, point] : rec_->points3D) {
      size_t num_registered = 0;
      for (const auto& el : point.track) num_registered += IsRegistered(el.image_id);
      if (num_registered < 2) continue;
      for (const auto& el : point.track) {
        if (!IsRegistered(el.image_id)) continue;
        const Image& image = rec_->images.at(el.image_id);
        AddImage(el.image_id);
        tie_blocks_.push_back(problem_->AddResidualBlock(
            ReprojectionErrorCost::Create(image.points2D.at(el.point2D_idx).xy),
            MakeLoss(options_.loss, options_.loss_scale_px), QuatData(el.image_id), TransData(el.image_id),
            point.xyz.data(), CameraData(image.camera_id)));
      }
    }
  }

  // Returns the number of datum-fixing priors added.
  size_t AddControlPoints(std::vector<ControlPointConstraint>* control_points) {
    size_t num_priors = 0;
    for (auto& cp : *control_points) {
      size_t num_obs = 0;
      for (const auto& obs : cp.observations) {
        if (!IsRegistered(obs.image_id)) continue;
        AddImage(obs.image_id);
        problem_->AddResidualBlock(ReprojectionErrorCost::Create(obs.xy), nullptr, QuatData(obs.image_id),
                                   TransData(obs.image_id), cp.xyz.data(),
                                   CameraData(rec_->images.at(obs.image_id).camera_id));
        ++num_obs;
      }
      if (cp.has_prior) {
        PSFM_CHECK((cp.prior_sigma_m.array() > 0).all());
        problem_->AddResidualBlock(PositionPriorCost::Create(cp.prior_xyz, cp.prior_sigma_m), nullptr, cp.xyz.data());
        ++num_priors;
      } else if (num_obs < 2) {
        problem_->AddParameterBlock(cp.xyz.data(), 3);
        problem_->SetParameterBlockConstant(cp.xyz.data());
      }
    }
    return num_priors;
  }

  size_t AddCenterPriors(const std::vector<CameraCenterPrior>& priors) {
    size_t n = 0;
    for (const auto& prior : priors) {
      // Only images constrained by observations take part (a lone pose has a free rotation).
      if (!IsRegistered(prior.image_id) || !added_images_.count(prior.image_id)) continue;
      PSFM_CHECK((prior.sigma_m.array() > 0).all());
      problem_->AddResidualBlock(CameraCenterPriorCost::Create(prior.center, prior.sigma_m), nullptr,
                                 QuatData(prior.image_id), TransData(prior.image_id));
      ++n;
    }
    return n;
  }

  double TieRmsePx() {
    if (tie_blocks_.empty()) return 0;
    ceres::Problem::EvaluateOptions eval;
    eval.residual_blocks = tie_blocks_;
    eval.apply_loss_function = false;
    eval.num_threads = options_.num_threads;
    double cost = 0;
    problem_->Evaluate(eval, &cost, nullptr, nullptr, nullptr);
    return std::sqrt(2 * cost / tie_blocks_.size());  // cost = 0.5 sum r^2 over 2-vectors
  }

  ceres::Solver::Summary Solve() {
    ceres::Solver::Options solver;
    solver.linear_solver_type = ceres::SPARSE_SCHUR;
    solver.max_num_iterations = options_.max_iterations;
    solver.function_tolerance = options_.function_tolerance;
    solver.num_threads = options_.num_threads;
    solver.logging_type = ceres::SILENT;
    solver.minimizer_progress_to_stdout = false;
    ceres::Solver::Summary summary;
    ceres::Solve(solver, problem_.get(), &summary);
    for (image_t id : added_images_) rec_->images.at(id).cam_from_world.rotation.normalize();
    return summary;
  }

  size_t NumResiduals() const { return static_cast<size_t>(problem_->NumResiduals()); }

 private:
  bool IsRegistered(image_t id) const {
    auto it = rec_->images.find(id);
    return it != rec_->images.end() && it->second.registered;
  }
  double* QuatData(image_t id) { return rec_->images.at(id).cam_from_world.rotation.coeffs().data(); }
  double* TransData(image_t id) { return rec_->images.at(id).cam_from_world.translation.data(); }
  double* CameraData(camera_t id) {
    Camera& camera = rec_->cameras.at(id);
    if (added_cameras_.insert(id).second) {
      problem_->AddParameterBlock(camera.params.data(), kNumBrownParams);
      problem_->SetParameterBlockConstant(camera.params.data());  // intrinsics fixed (the paper)
    }
    return camera.params.data();
  }
  void AddImage(image_t id) {
    if (!added_images_.insert(id).second) return;
    problem_->AddParameterBlock(QuatData(id), 4, new ceres::EigenQuaternionManifold);
    problem_->AddParameterBlock(TransData(id), 3);
  }

  AbsoluteBundleAdjustmentOptions options_;
  Reconstruction* rec_;
  std::unique_ptr<ceres::Problem> problem_;
  std::set<image_t> added_images_;
  std::set<camera_t> added_cameras_;
  std::vector<ceres::ResidualBlockId> tie_blocks_;
};

}  // namespace

void AbsoluteBundleAdjustmentOptions::Check() const {
  if (!(loss_scale_px > 0)) throw InputError("absolute BA: loss_scale_px must be > 0");
  if (max_iterations < 1) throw InputError("absolute BA: max_iterations must be >= 1");
  if (!(function_tolerance > 0)) throw InputError("absolute BA: function_tolerance must be > 0");
}

BundleAdjustmentSummary AbsoluteBundleAdjust(const AbsoluteBundleAdjustmentOptions& options,
                                             std::vector<ControlPointConstraint>* control_points,
                                             const std::vector<CameraCenterPrior>& center_priors,
                                             Reconstruction* rec) {
  PSFM_CHECK(control_points != nullptr && rec != nullptr);
  options.Check();
  Timer timer;
  BundleAdjustmentSummary out;
  AbsoluteProblem problem(options, rec);
  problem.AddTiePoints();
  const size_t num_point_priors = problem.AddControlPoints(control_points);
  const size_t num_center_priors = problem.AddCenterPriors(center_priors);
  if (num_point_priors + num_center_priors < 3) {
    out.message = "no datum: " + std::to_string(num_point_priors) + " control-point and " +
                  std::to_string(num_center_priors) + " camera-centre priors (need 3 in total)";
    return out;
  }
  out.num_residuals = problem.NumResiduals();
  out.initial_rmse_px = problem.TieRmsePx();
  const ceres::Solver::Summary summary = problem.Solve();
  out.final_rmse_px = problem.TieRmsePx();
  out.num_iterations = static_cast<int>(summary.iterations.size());
  out.success = summary.IsSolutionUsable();
  out.message = summary.BriefReport();
  out.time_s = timer.ElapsedSeconds();
  UpdateReprojectionErrors(rec);
  return out;
}

}  // namespace psfm
