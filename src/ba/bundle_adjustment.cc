// Ceres implementation of the BundleAdjuster interface: minimises paper Eq. 1 (sum of robust
// squared reprojection errors of the Brown camera model) over the poses of the variable images
// and the 3D points, intrinsics fixed unless refine_intrinsics.
#include "ba/bundle_adjustment.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <unordered_map>
#include <unordered_set>

#include <ceres/ceres.h>

#include "ba/cost_functions.h"
#include "core/check.h"
#include "core/thread_pool.h"
#include "core/timer.h"

namespace psfm {

void BundleAdjustmentOptions::Check() const {
  const std::vector<std::string> backends = BundleAdjusterBackendNames();
  if (std::find(backends.begin(), backends.end(), backend) == backends.end())
    throw InputError("BundleAdjustmentOptions.backend '" + backend + "' is not a BA backend");
  if (!(loss_scale_px > 0)) throw InputError("BundleAdjustmentOptions.loss_scale_px must be > 0");
  if (max_iterations < 1) throw InputError("BundleAdjustmentOptions.max_iterations must be >= 1");
  if (!(function_tolerance >= 0)) throw InputError("BundleAdjustmentOptions.function_tolerance must be >= 0");
  if (!(parameter_tolerance >= 0)) throw InputError("BundleAdjustmentOptions.parameter_tolerance must be >= 0");
  ceres.Check();
}

void CeresBundleAdjustmentOptions::Check() const {
  if (sparse_max_images < 1) throw InputError("BundleAdjustmentOptions.ceres.sparse_max_images must be >= 1");
  if (dense_max_images < 0) throw InputError("BundleAdjustmentOptions.ceres.dense_max_images must be >= 0");
  if (covisible_dense_max_images < 0)
    throw InputError("BundleAdjustmentOptions.ceres.covisible_dense_max_images must be >= 0");
  if (!(dense_min_covisibility >= 0 && dense_min_covisibility <= 1))
    throw InputError("BundleAdjustmentOptions.ceres.dense_min_covisibility must be in [0, 1]");
  if (!(initial_trust_region_radius > 0 && std::isfinite(initial_trust_region_radius)))
    throw InputError("BundleAdjustmentOptions.ceres.initial_trust_region_radius must be > 0 and finite");
}

namespace {

// One observation entering the problem.
struct Residual {
  image_t image_id;
  point3D_t point3D_id;
  point2D_t point2D_idx;
  bool constant_pose;
};

// The robust loss of the reprojection residuals (nullptr: squared loss), the one loss factory.
ceres::LossFunction* MakeLoss(LossType type, double scale_px) {
  switch (type) {
    case LossType::kHuber: return new ceres::HuberLoss(scale_px);
    case LossType::kCauchy: return new ceres::CauchyLoss(scale_px);
    case LossType::kTrivial: break;
  }
  return nullptr;
}

// Collects the points and observations described by `config` (deterministic order).
std::vector<Residual> CollectResiduals(const BundleAdjustmentConfig& config, const Reconstruction& rec,
                                       std::vector<point3D_t>* point_ids) {
  std::set<point3D_t> points;
  for (image_t id : config.variable_images)
    for (const Point2D& p : rec.images.at(id).points2D)
      if (p.HasPoint3D()) points.insert(p.point3D_id);
  if (!config.points_of_variable_images_only)
    for (image_t id : config.constant_images)
      for (const Point2D& p : rec.images.at(id).points2D)
        if (p.HasPoint3D()) points.insert(p.point3D_id);
  std::vector<Residual> residuals;
  point_ids->clear();
  for (point3D_t pid : points) {
    const size_t first = residuals.size();
    for (const TrackElement& el : rec.points3D.at(pid).track) {
      const bool variable = config.variable_images.count(el.image_id) > 0;
      const bool constant = config.constant_images.count(el.image_id) > 0;
      if (!variable && !constant) {
        if (!config.points_of_variable_images_only || !rec.images.at(el.image_id).registered) continue;
      }
      residuals.push_back(Residual{el.image_id, pid, el.point2D_idx, !variable});
    }
    if (residuals.size() - first < config.min_point_observations)
      residuals.resize(first);
    else
      point_ids->push_back(pid);
  }
  return residuals;
}

double Rmse(const Reconstruction& rec, const std::vector<Residual>& residuals) {
  if (residuals.empty()) return 0;
  double sum = 0;
  for (const Residual& r : residuals) {
    const double e = ReprojectionError(rec, rec.points3D.at(r.point3D_id), TrackElement{r.image_id, r.point2D_idx});
    sum += std::isfinite(e) ? e * e : 1e6;
  }
  return std::sqrt(sum / residuals.size());
}

// Index (0..2) of the largest |component| of the baseline from `image` to `center`, expressed
// in the image's camera frame: the translation component that carries the scale gauge.
int ScaleComponent(const Image& image, const Eigen::Vector3d& center) {
  const Eigen::Vector3d b = image.cam_from_world.rotation * (center - ProjectionCenter(image.cam_from_world));
  int k = 0;
  b.cwiseAbs().maxCoeff(&k);
  return k;
}

// A translation with one coordinate held fixed, as a manifold of full tangent size 3 whose
// k-th tangent direction has no effect (a zero Jacobian column, which LM's damping keeps
// regular). Equivalent to ceres::SubsetManifold(3, {k}), but every camera block keeps the
// same tangent size, so Ceres picks its statically sized Schur eliminator (<2, 3, 3>) instead
// of the dynamic one: ~20% less time per global BA (3.2 vs 4.0 s, bench/ba_solver_bench).
class TranslationFixedComponentManifold : public ceres::Manifold {
 public:
  explicit TranslationFixedComponentManifold(int k) : k_(k) {}
  int AmbientSize() const override { return 3; }
  int TangentSize() const override { return 3; }
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override {
    for (int i = 0; i < 3; ++i) x_plus_delta[i] = x[i] + (i == k_ ? 0.0 : delta[i]);
    return true;
  }
  bool PlusJacobian(const double*, double* jacobian) const override { return Projector(jacobian); }
  bool Minus(const double* y, const double* x, double* y_minus_x) const override {
    for (int i = 0; i < 3; ++i) y_minus_x[i] = i == k_ ? 0.0 : y[i] - x[i];
    return true;
  }
  bool MinusJacobian(const double*, double* jacobian) const override { return Projector(jacobian); }

 private:
  bool Projector(double* jacobian) const {  // 3x3 row-major identity without (k, k)
    for (int i = 0; i < 9; ++i) jacobian[i] = 0;
    for (int i = 0; i < 3; ++i) jacobian[4 * i] = i == k_ ? 0.0 : 1.0;
    return true;
  }
  int k_;
};

// The Ceres problem of one Solve: parameter blocks point into the reconstruction (and the
// control points); one loss for the tie-point residuals, owned here.
class CeresProblem {
 public:
  CeresProblem(const BundleAdjustmentOptions& options, const BundleAdjustmentConfig& config, Reconstruction* rec)
      : config_(config), rec_(rec), loss_(MakeLoss(options.loss, options.loss_scale_px)),
        analytic_(options.ceres.analytic_jacobians) {
    ceres::Problem::Options problem_options;
    problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    problem_ = std::make_unique<ceres::Problem>(problem_options);
    // Refined cameras: fy follows fx at the camera's current aspect ratio (one focal length).
    if (options.refine_intrinsics)
      for (const auto& [id, camera] : rec->cameras)
        if (!config.constant_cameras.count(id) && camera.fx() > 0) aspect_[id] = camera.fy() / camera.fx();
  }

  ceres::Problem* problem() { return problem_.get(); }
  const std::set<image_t>& constant_used() const { return constant_used_; }
  const std::set<camera_t>& cameras_used() const { return cameras_used_; }
  double aspect(camera_t id) const { return aspect_.at(id); }

  void AddTiePoints(const std::vector<Residual>& residuals) {
    for (const Residual& r : residuals) {
      const Image& image = rec_->images.at(r.image_id);
      AddObservation(r.image_id, image.points2D[r.point2D_idx].xy, rec_->points3D.at(r.point3D_id).xyz.data(),
                     r.constant_pose, loss_.get());
    }
  }

  // Control points and camera-centre priors of config.priors; returns the number of priors.
  size_t AddPriors() {
    const BundleAdjustmentPriors& priors = config_.priors;
    size_t num_priors = 0;
    if (priors.control_points)
      for (ControlPointConstraint& cp : *priors.control_points) num_priors += AddControlPoint(&cp);
    for (const CameraCenterPrior& prior : priors.camera_centers) {
      if (!config_.variable_images.count(prior.image_id)) continue;
      Rigid3d& pose = rec_->images.at(prior.image_id).cam_from_world;
      if (!problem_->HasParameterBlock(pose.rotation.coeffs().data())) continue;
      PSFM_CHECK((prior.sigma_m.array() > 0).all());
      problem_->AddResidualBlock(CameraCenterPriorCost::Create(prior.center, prior.sigma_m), nullptr,
                                 pose.rotation.coeffs().data(), pose.translation.data());
      ++num_priors;
    }
    return num_priors;
  }

  // Manifolds: unit quaternions of the variable images; refined intrinsics vary only in the
  // focal length (fx; fy follows) and radial k1, k2, plus the principal point if asked (as
  // COLMAP refines focal and radial terms): k3 and the tangential terms are poorly constrained
  // by a UAV block and, left free from an EXIF prior, drift. Fixed intrinsics are baked into
  // the cost functors.
  void SetManifolds(bool refine_principal_point) {
    for (image_t id : config_.variable_images) {
      double* q = rec_->images.at(id).cam_from_world.rotation.coeffs().data();
      if (problem_->HasParameterBlock(q)) problem_->SetManifold(q, new ceres::EigenQuaternionManifold);
    }
    std::vector<int> fixed_params = {kFy, kK3, kP1, kP2};
    if (!refine_principal_point) fixed_params.insert(fixed_params.end(), {kCx, kCy});
    for (camera_t id : cameras_used_) {
      double* params = rec_->cameras.at(id).params.data();
      if (problem_->HasParameterBlock(params))
        problem_->SetManifold(params, new ceres::SubsetManifold(kNumBrownParams, fixed_params));
    }
    for (point3D_t id : config_.constant_points) {
      auto it = rec_->points3D.find(id);
      if (it != rec_->points3D.end() && problem_->HasParameterBlock(it->second.xyz.data()))
        problem_->SetParameterBlockConstant(it->second.xyz.data());
    }
  }

 private:
  // One reprojection residual of `xyz` in image_id (pose variable unless constant_pose).
  void AddObservation(image_t image_id, const Eigen::Vector2d& xy, double* xyz, bool constant_pose,
                      ceres::LossFunction* loss) {
    Image& image = rec_->images.at(image_id);
    double* camera_params = rec_->cameras.at(image.camera_id).params.data();
    const auto refined = aspect_.find(image.camera_id);
    const bool fixed_camera = refined == aspect_.end();
    if (!fixed_camera) cameras_used_.insert(image.camera_id);
    const double fy_over_fx = fixed_camera ? 0.0 : refined->second;
    Rigid3d& pose = image.cam_from_world;
    if (constant_pose) {
      constant_used_.insert(image_id);
      if (fixed_camera) {
        problem_->AddResidualBlock(
            analytic_ ? new AnalyticConstantPoseFixedCameraCost(pose.rotation, pose.translation, camera_params, xy)
                      : ReprojectionErrorConstantPoseFixedCameraCost::Create(pose.rotation, pose.translation,
                                                                            camera_params, xy),
            loss, xyz);
      } else {
        problem_->AddResidualBlock(
            ReprojectionErrorConstantPoseCost::Create(pose.rotation, pose.translation, xy, fy_over_fx), loss, xyz,
            camera_params);
      }
    } else if (fixed_camera) {
      problem_->AddResidualBlock(analytic_ ? new AnalyticFixedCameraCost(camera_params, xy)
                                           : ReprojectionErrorFixedCameraCost::Create(camera_params, xy),
                                 loss, pose.rotation.coeffs().data(), pose.translation.data(), xyz);
    } else {
      problem_->AddResidualBlock(ReprojectionErrorCost::Create(xy, fy_over_fx), loss, pose.rotation.coeffs().data(),
                                 pose.translation.data(), xyz, camera_params);
    }
  }

  // Observations in the problem's images (no robust loss), then the prior; returns 1 with a prior.
  size_t AddControlPoint(ControlPointConstraint* cp) {
    size_t num_obs = 0;
    for (const ControlPointObservation& obs : cp->observations) {
      const bool variable = config_.variable_images.count(obs.image_id) > 0;
      if (!variable && !config_.constant_images.count(obs.image_id)) continue;
      AddObservation(obs.image_id, obs.xy, cp->xyz.data(), !variable, nullptr);
      ++num_obs;
    }
    if (cp->has_prior) {
      PSFM_CHECK((cp->prior_sigma_m.array() > 0).all());
      problem_->AddResidualBlock(PositionPriorCost::Create(cp->prior_xyz, cp->prior_sigma_m), nullptr, cp->xyz.data());
      return 1;
    }
    if (num_obs < 2) {
      problem_->AddParameterBlock(cp->xyz.data(), 3);
      problem_->SetParameterBlockConstant(cp->xyz.data());
    }
    return 0;
  }

  const BundleAdjustmentConfig& config_;
  Reconstruction* rec_;
  std::unique_ptr<ceres::LossFunction> loss_;
  bool analytic_;                            // options.ceres.analytic_jacobians
  std::unique_ptr<ceres::Problem> problem_;  // declared after loss_: destroyed before it
  std::set<image_t> constant_used_;
  std::set<camera_t> cameras_used_;
  std::map<camera_t, double> aspect_;
};

class CeresBundleAdjuster : public BundleAdjuster {
 public:
  explicit CeresBundleAdjuster(const BundleAdjustmentOptions& options) : options_(options) { options_.Check(); }

  BundleAdjustmentSummary Solve(const BundleAdjustmentConfig& config, Reconstruction* rec) override;

 private:
  void FixGauge(const BundleAdjustmentConfig& config, const std::set<image_t>& constant_used, Reconstruction* rec,
                ceres::Problem* problem) const;
  BASolver ChooseSolver(const BundleAdjustmentConfig& config, const Reconstruction& rec,
                        BundleAdjustmentSummary* summary) const;
  void SetSolverOptions(BASolver choice, ceres::Solver::Options* solver, BundleAdjustmentSummary* summary) const;

  BundleAdjustmentOptions options_;
};

BundleAdjustmentSummary CeresBundleAdjuster::Solve(const BundleAdjustmentConfig& config, Reconstruction* rec) {
  Timer timer;
  BundleAdjustmentSummary summary;
  for (image_t id : config.variable_images)
    PSFM_CHECK_MSG(rec->images.count(id) && rec->images.at(id).registered, "variable image " << id);
  for (image_t id : config.constant_images)
    PSFM_CHECK_MSG(rec->images.count(id) && rec->images.at(id).registered, "constant image " << id);
  std::vector<point3D_t> point_ids;
  const std::vector<Residual> residuals = CollectResiduals(config, *rec, &point_ids);
  summary.num_residuals = residuals.size();
  summary.num_points = point_ids.size();
  summary.num_variable_images = config.variable_images.size();
  if (residuals.empty()) {
    summary.message = "no residuals";
    return summary;
  }

  CeresProblem problem(options_, config, rec);
  problem.AddTiePoints(residuals);
  const size_t num_priors = problem.AddPriors();
  if (num_priors < config.priors.min_num_priors) {
    summary.message = "no datum: " + std::to_string(num_priors) + " priors (need " +
                      std::to_string(config.priors.min_num_priors) + ")";
    return summary;
  }
  summary.initial_rmse_px = Rmse(*rec, residuals);
  summary.num_constant_images = problem.constant_used().size();
  problem.SetManifolds(options_.refine_principal_point);
  if (config.fix_gauge) FixGauge(config, problem.constant_used(), rec, problem.problem());

  ceres::Solver::Options solver_options;
  SetSolverOptions(ChooseSolver(config, *rec, &summary), &solver_options, &summary);
  // No explicit elimination ordering: Ceres' own Schur ordering follows the (deterministic)
  // insertion order, whereas a ParameterBlockOrdering is keyed by address and would make the
  // floating-point summation order, hence the last bits, vary from run to run.

  ceres::Solver::Summary ceres_summary;
  ceres::Solve(solver_options, problem.problem(), &ceres_summary);
  for (image_t id : config.variable_images) rec->images.at(id).cam_from_world.rotation.normalize();
  for (camera_t id : problem.cameras_used()) {
    Camera& camera = rec->cameras.at(id);
    camera.params[kFy] = camera.params[kFx] * problem.aspect(id);
  }

  summary.success = ceres_summary.IsSolutionUsable();
  summary.num_iterations = static_cast<int>(ceres_summary.iterations.size());
  summary.message = ceres_summary.message;
  summary.final_rmse_px = Rmse(*rec, residuals);
  summary.time_s = timer.ElapsedSeconds();
  return summary;
}

void CeresBundleAdjuster::FixGauge(const BundleAdjustmentConfig& config, const std::set<image_t>& constant_used,
                                   Reconstruction* rec, ceres::Problem* problem) const {
  std::vector<image_t> variable;
  for (image_t id : config.variable_images)
    if (problem->HasParameterBlock(rec->images.at(id).cam_from_world.translation.data())) variable.push_back(id);
  if (variable.empty() || constant_used.size() >= 2) return;
  Eigen::Vector3d anchor_center;
  size_t next = 0;
  if (constant_used.empty()) {
    Rigid3d& first = rec->images.at(variable[0]).cam_from_world;
    problem->SetParameterBlockConstant(first.rotation.coeffs().data());
    problem->SetParameterBlockConstant(first.translation.data());
    anchor_center = ProjectionCenter(first);
    next = 1;
  } else {
    anchor_center = ProjectionCenter(rec->images.at(*constant_used.begin()).cam_from_world);
  }
  if (next >= variable.size()) return;
  Image& second = rec->images.at(variable[next]);
  const int k = ScaleComponent(second, anchor_center);
  problem->SetManifold(second.cam_from_world.translation.data(), new TranslationFixedComponentManifold(k));
}

BASolver CeresBundleAdjuster::ChooseSolver(const BundleAdjustmentConfig& config, const Reconstruction& rec,
                                           BundleAdjustmentSummary* summary) const {
  const CeresBundleAdjustmentOptions& o = options_.ceres;
  if (o.solver != BASolver::kAuto) return o.solver;
  const int n = static_cast<int>(config.variable_images.size());
  if (n <= o.dense_max_images) return BASolver::kDenseSchur;
  if (n <= o.covisible_dense_max_images) {
    summary->covisibility = CovisibilityDensity(rec, config.variable_images);
    if (summary->covisibility >= o.dense_min_covisibility) return BASolver::kDenseSchur;
  }
  return n <= o.sparse_max_images ? BASolver::kSparseSchur : BASolver::kIterativeSchur;
}

void CeresBundleAdjuster::SetSolverOptions(BASolver choice, ceres::Solver::Options* solver,
                                           BundleAdjustmentSummary* summary) const {
  switch (choice) {
    case BASolver::kDenseSchur:
      solver->linear_solver_type = ceres::DENSE_SCHUR;
      summary->solver = "DENSE_SCHUR";
      break;
    case BASolver::kSparseSchur:
    case BASolver::kAuto:
      solver->linear_solver_type = ceres::SPARSE_SCHUR;
      solver->sparse_linear_algebra_library_type =
          ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE) ? ceres::SUITE_SPARSE
                                                                                : ceres::EIGEN_SPARSE;
      summary->solver = "SPARSE_SCHUR";
      break;
    case BASolver::kIterativeSchur:
      solver->linear_solver_type = ceres::ITERATIVE_SCHUR;
      solver->preconditioner_type = ceres::SCHUR_JACOBI;
      summary->solver = "ITERATIVE_SCHUR";
      break;
  }
  solver->max_num_iterations = options_.max_iterations;
  solver->function_tolerance = options_.function_tolerance;
  solver->gradient_tolerance = 1e-10;
  solver->parameter_tolerance = options_.parameter_tolerance;
  solver->num_threads = ResolveThreads(options_.num_threads);
  solver->logging_type = ceres::SILENT;
  solver->minimizer_progress_to_stdout = false;
  solver->initial_trust_region_radius = options_.ceres.initial_trust_region_radius;
  solver->max_trust_region_radius = std::max(solver->max_trust_region_radius, solver->initial_trust_region_radius);
}

}  // namespace

double CovisibilityDensity(const Reconstruction& rec, const std::set<image_t>& images) {
  const size_t n = images.size();
  if (n < 2) return 0;
  std::unordered_map<image_t, size_t> index;
  for (image_t id : images) index.emplace(id, index.size());
  std::vector<bool> linked(n * n, false);  // upper triangle, row-major
  std::vector<size_t> in_track;
  for (const auto& [point_id, point] : rec.points3D) {
    in_track.clear();
    for (const TrackElement& el : point.track) {
      auto it = index.find(el.image_id);
      if (it != index.end()) in_track.push_back(it->second);
    }
    for (size_t a = 0; a < in_track.size(); ++a)
      for (size_t b = a + 1; b < in_track.size(); ++b) {
        const auto [i, j] = std::minmax(in_track[a], in_track[b]);
        if (i != j) linked[i * n + j] = true;
      }
  }
  const size_t num_linked = std::count(linked.begin(), linked.end(), true);
  return static_cast<double>(num_linked) / (n * (n - 1) / 2);
}

std::unique_ptr<BundleAdjuster> MakeCeresBundleAdjuster(const BundleAdjustmentOptions& options) {
  return std::make_unique<CeresBundleAdjuster>(options);
}

std::unique_ptr<BundleAdjuster> MakeCeresIterativeBundleAdjuster(const BundleAdjustmentOptions& options) {
  BundleAdjustmentOptions iterative = options;
  iterative.ceres.solver = BASolver::kIterativeSchur;
  return std::make_unique<CeresBundleAdjuster>(iterative);
}

BundleAdjustmentSummary GlobalBundleAdjust(const BundleAdjustmentOptions& options, Reconstruction* rec) {
  BundleAdjustmentConfig config;
  for (image_t id : RegisteredImageIds(*rec)) config.variable_images.insert(id);
  return MakeBundleAdjuster(options)->Solve(config, rec);
}

}  // namespace psfm
