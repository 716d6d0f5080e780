// Ceres implementation of the BundleAdjuster interface: minimises paper Eq. 1 (sum of robust
// squared reprojection errors of the Brown camera model) over the poses of the variable images
// and the 3D points, intrinsics fixed unless refine_intrinsics.
#include "ba/bundle_adjustment.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <map>
#include <memory>
#include <unordered_map>
#include <unordered_set>

#include <ceres/ceres.h>

#include "ba/cost_functions.h"
#include "core/blas_threads.h"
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
  if (!(iterative_min_covisibility >= 0))
    throw InputError("BundleAdjustmentOptions.ceres.iterative_min_covisibility must be >= 0 (above 1: never)");
  if (!(initial_trust_region_radius > 0 && std::isfinite(initial_trust_region_radius)))
    throw InputError("BundleAdjustmentOptions.ceres.initial_trust_region_radius must be > 0 and finite");
  if (!(lapack_dense_min_covisibility >= 0 && lapack_dense_min_covisibility <= 1))
    throw InputError("BundleAdjustmentOptions.ceres.lapack_dense_min_covisibility must be in [0, 1]");
  if (dense_lapack_min_images < 0)
    throw InputError("BundleAdjustmentOptions.ceres.dense_lapack_min_images must be >= 0 (0: never)");
}

namespace {

// One observation entering the problem.
struct Residual {
  image_t image_id;
  point3D_t point3D_id;
  point2D_t point2D_idx;
  bool constant_pose;
  size_t point_index;  // into CollectResiduals' point_ids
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
      residuals.push_back(Residual{el.image_id, pid, el.point2D_idx, !variable, point_ids->size()});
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

// The pose block (kPoseSize: quaternion x, y, z, w, then translation) as one manifold of tangent
// size 6: the quaternion as ceres::EigenQuaternionManifold, the translation Euclidean, or, for
// the gauge, with its k-th coordinate held fixed (a zero Jacobian column, which LM's damping
// keeps regular). The fixed coordinate keeps the tangent size, so every camera block has one
// size and Ceres picks its statically sized Schur eliminator (<2, 3, 6>).
class PoseManifold : public ceres::Manifold {
 public:
  explicit PoseManifold(int fixed_translation_component = -1) : k_(fixed_translation_component) {}
  int AmbientSize() const override { return kPoseSize; }
  int TangentSize() const override { return 6; }
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override {
    if (!quaternion_.Plus(x, delta, x_plus_delta)) return false;
    for (int i = 0; i < 3; ++i) x_plus_delta[4 + i] = x[4 + i] + (i == k_ ? 0.0 : delta[3 + i]);
    return true;
  }
  bool PlusJacobian(const double* x, double* jacobian) const override {  // 7 x 6, row-major
    double q[12];
    if (!quaternion_.PlusJacobian(x, q)) return false;
    std::fill_n(jacobian, kPoseSize * 6, 0.0);
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 3; ++c) jacobian[6 * r + c] = q[3 * r + c];
    for (int i = 0; i < 3; ++i) jacobian[6 * (4 + i) + 3 + i] = i == k_ ? 0.0 : 1.0;
    return true;
  }
  bool Minus(const double* y, const double* x, double* y_minus_x) const override {
    if (!quaternion_.Minus(y, x, y_minus_x)) return false;
    for (int i = 0; i < 3; ++i) y_minus_x[3 + i] = i == k_ ? 0.0 : y[4 + i] - x[4 + i];
    return true;
  }
  bool MinusJacobian(const double* x, double* jacobian) const override {  // 6 x 7, row-major
    double q[12];
    if (!quaternion_.MinusJacobian(x, q)) return false;
    std::fill_n(jacobian, 6 * kPoseSize, 0.0);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) jacobian[kPoseSize * r + c] = q[4 * r + c];
    for (int i = 0; i < 3; ++i) jacobian[kPoseSize * (3 + i) + 4 + i] = i == k_ ? 0.0 : 1.0;
    return true;
  }

 private:
  ceres::EigenQuaternionManifold quaternion_;
  int k_;
};

// Copies of every parameter block of one Solve in one array, in a fixed layout: the 3D points
// (CollectResiduals' order: ascending id), the control points (list order), the variable images'
// poses (kPoseSize, ascending id), the refined cameras (ascending id).
// Ceres orders the blocks of an elimination group by address, so this layout, not where the
// reconstruction's nodes happen to live on the heap, fixes the order of the solve and so its
// rounding: the explicit elimination ordering (points first) is then deterministic.
class StagedParameters {
 public:
  StagedParameters(const std::vector<point3D_t>& point_ids, const std::vector<ControlPointConstraint>* control_points,
                   const std::set<image_t>& images, const std::set<camera_t>& cameras, const Reconstruction& rec)
      : point_ids_(point_ids) {
    const size_t num_control = control_points ? control_points->size() : 0;
    control_offset_ = 3 * point_ids.size();
    pose_offset_ = control_offset_ + 3 * num_control;
    camera_offset_ = pose_offset_ + kPoseSize * images.size();
    values_.resize(camera_offset_ + kNumBrownParams * cameras.size());
    for (size_t i = 0; i < point_ids.size(); ++i)
      Eigen::Map<Eigen::Vector3d>(point(i)) = rec.points3D.at(point_ids[i]).xyz;
    for (size_t i = 0; i < num_control; ++i) Eigen::Map<Eigen::Vector3d>(control_point(i)) = (*control_points)[i].xyz;
    for (image_t id : images) {
      const size_t k = image_index_.size();
      image_index_.emplace(id, k);
      const Rigid3d& cam_from_world = rec.images.at(id).cam_from_world;
      Eigen::Map<Eigen::Vector4d>(pose(id)) = cam_from_world.rotation.coeffs();
      Eigen::Map<Eigen::Vector3d>(pose(id) + 4) = cam_from_world.translation;
    }
    for (camera_t id : cameras) {
      const size_t k = camera_index_.size();
      camera_index_.emplace(id, k);
      std::copy_n(rec.cameras.at(id).params.data(), kNumBrownParams, camera(id));
    }
  }

  double* point(size_t index) { return values_.data() + 3 * index; }
  double* control_point(size_t index) { return values_.data() + control_offset_ + 3 * index; }
  double* pose(image_t id) { return values_.data() + pose_offset_ + kPoseSize * image_index_.at(id); }
  double* camera(camera_t id) { return values_.data() + camera_offset_ + kNumBrownParams * camera_index_.at(id); }
  size_t num_points() const { return point_ids_.size(); }
  point3D_t point_id(size_t index) const { return point_ids_[index]; }
  size_t num_control_points() const { return (pose_offset_ - control_offset_) / 3; }
  const std::map<image_t, size_t>& images() const { return image_index_; }
  const std::map<camera_t, size_t>& cameras() const { return camera_index_; }

  // Copies the values back into the reconstruction and the control points.
  void WriteBack(Reconstruction* rec, std::vector<ControlPointConstraint>* control_points) {
    for (size_t i = 0; i < point_ids_.size(); ++i) rec->points3D.at(point_ids_[i]).xyz = Eigen::Map<Eigen::Vector3d>(point(i));
    for (size_t i = 0; i < num_control_points(); ++i)
      (*control_points)[i].xyz = Eigen::Map<Eigen::Vector3d>(control_point(i));
    for (const auto& [id, k] : image_index_) {
      Rigid3d& cam_from_world = rec->images.at(id).cam_from_world;
      cam_from_world.rotation.coeffs() = Eigen::Map<Eigen::Vector4d>(pose(id));
      cam_from_world.translation = Eigen::Map<Eigen::Vector3d>(pose(id) + 4);
    }
    for (const auto& [id, k] : camera_index_) std::copy_n(camera(id), kNumBrownParams, rec->cameras.at(id).params.data());
  }

 private:
  std::vector<point3D_t> point_ids_;
  size_t control_offset_ = 0, pose_offset_ = 0, camera_offset_ = 0;
  std::map<image_t, size_t> image_index_;
  std::map<camera_t, size_t> camera_index_;
  std::vector<double> values_;
};

// The Ceres problem of one Solve: parameter blocks in a StagedParameters (written back by
// WriteBack); one loss for the tie-point residuals; the cost functions owned here, the analytic
// fixed-camera ones (nearly every residual of the default BA) in two deques, so Ceres keeps no
// ownership table and building and destroying a problem costs fewer allocations.
class CeresProblem {
 public:
  CeresProblem(const BundleAdjustmentOptions& options, const BundleAdjustmentConfig& config,
               const std::vector<point3D_t>& point_ids, Reconstruction* rec)
      : config_(config), rec_(rec), loss_(MakeLoss(options.loss, options.loss_scale_px)),
        analytic_(options.ceres.analytic_jacobians),
        aspect_(RefinedCameras(options, config, *rec)),
        staged_(point_ids, config.priors.control_points, config.variable_images, Keys(aspect_), *rec) {
    ceres::Problem::Options problem_options;
    problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    problem_options.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    // Every residual's parameter blocks are distinct staged blocks of the sizes declared by
    // its cost function: Ceres' per-residual checks would only cost time.
    problem_options.disable_all_safety_checks = true;
    problem_ = std::make_unique<ceres::Problem>(problem_options);
  }

  ceres::Problem* problem() { return problem_.get(); }
  StagedParameters& staged() { return staged_; }
  const std::set<image_t>& constant_used() const { return constant_used_; }
  const std::set<camera_t>& cameras_used() const { return cameras_used_; }
  double aspect(camera_t id) const { return aspect_.at(id); }

  void AddTiePoints(const std::vector<Residual>& residuals) {
    for (const Residual& r : residuals) {
      const Image& image = rec_->images.at(r.image_id);
      AddObservation(r.image_id, image.points2D[r.point2D_idx].xy, staged_.point(r.point_index), r.constant_pose,
                     loss_.get(), /*pooled=*/true);
    }
  }

  // Points in elimination group 0, poses and cameras in group 1, each in the staged layout.
  std::shared_ptr<ceres::ParameterBlockOrdering> EliminationOrdering() {
    auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
    auto add = [&](double* block, int group) {
      if (problem_->HasParameterBlock(block)) ordering->AddElementToGroup(block, group);
    };
    for (size_t i = 0; i < staged_.num_points(); ++i) add(staged_.point(i), 0);
    for (size_t i = 0; i < staged_.num_control_points(); ++i) add(staged_.control_point(i), 0);
    for (const auto& [id, k] : staged_.images()) add(staged_.pose(id), 1);
    for (const auto& [id, k] : staged_.cameras()) add(staged_.camera(id), 1);
    PSFM_CHECK(ordering->NumElements() == problem_->NumParameterBlocks());
    return ordering;
  }

  // Control points and camera-centre priors of config.priors; returns the number of priors.
  size_t AddPriors() {
    const BundleAdjustmentPriors& priors = config_.priors;
    size_t num_priors = 0;
    if (priors.control_points)
      for (size_t i = 0; i < priors.control_points->size(); ++i)
        num_priors += AddControlPoint((*priors.control_points)[i], staged_.control_point(i));
    for (const CameraCenterPrior& prior : priors.camera_centers) {
      if (!config_.variable_images.count(prior.image_id)) continue;
      double* pose = staged_.pose(prior.image_id);
      if (!problem_->HasParameterBlock(pose)) continue;
      PSFM_CHECK((prior.sigma_m.array() > 0).all());
      problem_->AddResidualBlock(Own(CameraCenterPriorCost::Create(prior.center, prior.sigma_m)), nullptr, pose);
      ++num_priors;
    }
    return num_priors;
  }

  // Manifolds: the variable images' poses (PoseManifold; the gauge's translation component
  // fixed_component[image], see FixGauge); refined intrinsics vary only in the
  // focal length (fx; fy follows) and radial k1, k2, plus the principal point if asked (as
  // COLMAP refines focal and radial terms): k3 and the tangential terms are poorly constrained
  // by a UAV block and, left free from an EXIF prior, drift. Fixed intrinsics are baked into
  // the cost functors.
  void SetManifolds(bool refine_principal_point, const std::map<image_t, int>& fixed_component) {
    for (image_t id : config_.variable_images) {
      double* pose = staged_.pose(id);
      auto k = fixed_component.find(id);
      if (problem_->HasParameterBlock(pose))
        problem_->SetManifold(pose, new PoseManifold(k == fixed_component.end() ? -1 : k->second));
    }
    std::vector<int> fixed_params = {kFy, kK3, kP1, kP2};
    if (!refine_principal_point) fixed_params.insert(fixed_params.end(), {kCx, kCy});
    for (camera_t id : cameras_used_) {
      double* params = staged_.camera(id);
      if (problem_->HasParameterBlock(params))
        problem_->SetManifold(params, new ceres::SubsetManifold(kNumBrownParams, fixed_params));
    }
    if (!config_.constant_points.empty())
      for (size_t i = 0; i < staged_.num_points(); ++i)
        if (config_.constant_points.count(staged_.point_id(i)) && problem_->HasParameterBlock(staged_.point(i)))
          problem_->SetParameterBlockConstant(staged_.point(i));
  }

 private:
  // One reprojection residual of `xyz` in image_id (pose variable unless constant_pose).
  // pooled: an analytic fixed-camera cost goes into the deques (tie points; the few
  // control-point observations are allocated one by one).
  void AddObservation(image_t image_id, const Eigen::Vector2d& xy, double* xyz, bool constant_pose,
                      ceres::LossFunction* loss, bool pooled) {
    const Image& image = rec_->images.at(image_id);
    const auto refined = aspect_.find(image.camera_id);
    const bool fixed_camera = refined == aspect_.end();
    // A fixed camera's intrinsics are copied into the cost; a refined one is a staged block.
    const double* fixed_params = rec_->cameras.at(image.camera_id).params.data();
    double* camera_params = fixed_camera ? nullptr : staged_.camera(image.camera_id);
    if (!fixed_camera) cameras_used_.insert(image.camera_id);
    const double fy_over_fx = fixed_camera ? 0.0 : refined->second;
    const Rigid3d& pose = image.cam_from_world;
    if (constant_pose) {
      constant_used_.insert(image_id);
      if (fixed_camera && analytic_) {
        ceres::CostFunction* cost =
            pooled ? &constant_pose_costs_.emplace_back(pose.rotation, pose.translation, fixed_params, xy)
                   : Own(new AnalyticConstantPoseFixedCameraCost(pose.rotation, pose.translation, fixed_params, xy));
        problem_->AddResidualBlock(cost, loss, xyz);
      } else if (fixed_camera) {
        problem_->AddResidualBlock(
            Own(ReprojectionErrorConstantPoseFixedCameraCost::Create(pose.rotation, pose.translation, fixed_params, xy)),
            loss, xyz);
      } else {
        problem_->AddResidualBlock(
            Own(ReprojectionErrorConstantPoseCost::Create(pose.rotation, pose.translation, xy, fy_over_fx)), loss, xyz,
            camera_params);
      }
      return;
    }
    double* pose_block = staged_.pose(image_id);
    if (fixed_camera && analytic_) {
      ceres::CostFunction* cost = pooled ? &variable_pose_costs_.emplace_back(fixed_params, xy)
                                         : Own(new AnalyticFixedCameraCost(fixed_params, xy));
      problem_->AddResidualBlock(cost, loss, pose_block, xyz);
    } else if (fixed_camera) {
      problem_->AddResidualBlock(Own(ReprojectionErrorFixedCameraCost::Create(fixed_params, xy)), loss, pose_block, xyz);
    } else {
      problem_->AddResidualBlock(Own(ReprojectionErrorCost::Create(xy, fy_over_fx)), loss, pose_block, xyz,
                                 camera_params);
    }
  }

  ceres::CostFunction* Own(ceres::CostFunction* cost) {
    owned_costs_.emplace_back(cost);
    return cost;
  }

  static std::map<camera_t, double> RefinedCameras(const BundleAdjustmentOptions& options,
                                                   const BundleAdjustmentConfig& config, const Reconstruction& rec) {
    // Refined cameras: fy follows fx at the camera's current aspect ratio (one focal length).
    std::map<camera_t, double> aspect;
    if (options.refine_intrinsics)
      for (const auto& [id, camera] : rec.cameras)
        if (!config.constant_cameras.count(id) && camera.fx() > 0) aspect[id] = camera.fy() / camera.fx();
    return aspect;
  }
  static std::set<camera_t> Keys(const std::map<camera_t, double>& map) {
    std::set<camera_t> keys;
    for (const auto& kv : map) keys.insert(kv.first);
    return keys;
  }

  // Observations in the problem's images (no robust loss), then the prior; returns 1 with a prior.
  size_t AddControlPoint(const ControlPointConstraint& cp, double* xyz) {
    size_t num_obs = 0;
    for (const ControlPointObservation& obs : cp.observations) {
      const bool variable = config_.variable_images.count(obs.image_id) > 0;
      if (!variable && !config_.constant_images.count(obs.image_id)) continue;
      AddObservation(obs.image_id, obs.xy, xyz, !variable, nullptr, /*pooled=*/false);
      ++num_obs;
    }
    if (cp.has_prior) {
      PSFM_CHECK((cp.prior_sigma_m.array() > 0).all());
      problem_->AddResidualBlock(Own(PositionPriorCost::Create(cp.prior_xyz, cp.prior_sigma_m)), nullptr, xyz);
      return 1;
    }
    if (num_obs < 2) {
      problem_->AddParameterBlock(xyz, 3);
      problem_->SetParameterBlockConstant(xyz);
    }
    return 0;
  }

  const BundleAdjustmentConfig& config_;
  Reconstruction* rec_;
  std::unique_ptr<ceres::LossFunction> loss_;
  bool analytic_;                            // options.ceres.analytic_jacobians
  std::map<camera_t, double> aspect_;        // refined cameras: fy / fx
  StagedParameters staged_;
  // Deques: elements never move (the problem keeps their addresses), allocated in chunks.
  std::deque<AnalyticConstantPoseFixedCameraCost> constant_pose_costs_;
  std::deque<AnalyticFixedCameraCost> variable_pose_costs_;
  std::vector<std::unique_ptr<ceres::CostFunction>> owned_costs_;
  std::unique_ptr<ceres::Problem> problem_;  // declared after the losses and costs: destroyed first
  std::set<image_t> constant_used_;
  std::set<camera_t> cameras_used_;
};

class CeresBundleAdjuster : public BundleAdjuster {
 public:
  explicit CeresBundleAdjuster(const BundleAdjustmentOptions& options) : options_(options) { options_.Check(); }

  BundleAdjustmentSummary Solve(const BundleAdjustmentConfig& config, Reconstruction* rec) override;

 private:
  // Holds the gauge (BundleAdjustmentConfig::fix_gauge); returns the image whose translation
  // component carries the scale and that component (for SetManifolds).
  std::map<image_t, int> FixGauge(const BundleAdjustmentConfig& config, const std::set<image_t>& constant_used,
                                  const Reconstruction& rec, CeresProblem* problem) const;
  BASolver ChooseSolver(const BundleAdjustmentConfig& config, const Reconstruction& rec,
                        BundleAdjustmentSummary* summary) const;
  void SetSolverOptions(BASolver choice, size_t num_variable_images, ceres::Solver::Options* solver,
                        BundleAdjustmentSummary* summary) const;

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

  CeresProblem problem(options_, config, point_ids, rec);
  problem.AddTiePoints(residuals);
  const size_t num_priors = problem.AddPriors();
  if (num_priors < config.priors.min_num_priors) {
    summary.message = "no datum: " + std::to_string(num_priors) + " priors (need " +
                      std::to_string(config.priors.min_num_priors) + ")";
    return summary;
  }
  summary.initial_rmse_px = Rmse(*rec, residuals);
  summary.num_constant_images = problem.constant_used().size();
  std::map<image_t, int> fixed_component;
  if (config.fix_gauge) fixed_component = FixGauge(config, problem.constant_used(), *rec, &problem);
  problem.SetManifolds(options_.refine_principal_point, fixed_component);

  ceres::Solver::Options solver_options;
  SetSolverOptions(ChooseSolver(config, *rec, &summary), config.variable_images.size(), &solver_options, &summary);
  // Points first, in the staged layout: spares Ceres the search for an independent set
  // (ComputeStableSchurOrdering, 7% of the mapper's time) and, the layout being fixed, keeps the
  // solve independent of heap addresses.
  solver_options.linear_solver_ordering = problem.EliminationOrdering();

  ceres::Solver::Summary ceres_summary;
  {
    // OpenBLAS's thread count is process-wide: this solve's, restored after it (core/blas_threads.h).
    const ScopedBlasThreads blas(solver_options.dense_linear_algebra_library_type == ceres::LAPACK
                                     ? solver_options.num_threads
                                     : 0);
    ceres::Solve(solver_options, problem.problem(), &ceres_summary);
  }
  problem.staged().WriteBack(rec, config.priors.control_points);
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

std::map<image_t, int> CeresBundleAdjuster::FixGauge(const BundleAdjustmentConfig& config,
                                                    const std::set<image_t>& constant_used, const Reconstruction& rec,
                                                    CeresProblem* problem) const {
  std::map<image_t, int> fixed_component;
  ceres::Problem* ceres_problem = problem->problem();
  StagedParameters& staged = problem->staged();
  std::vector<image_t> variable;
  for (image_t id : config.variable_images)
    if (ceres_problem->HasParameterBlock(staged.pose(id))) variable.push_back(id);
  if (variable.empty() || constant_used.size() >= 2) return fixed_component;
  Eigen::Vector3d anchor_center;
  size_t next = 0;
  if (constant_used.empty()) {
    ceres_problem->SetParameterBlockConstant(staged.pose(variable[0]));
    anchor_center = ProjectionCenter(rec.images.at(variable[0]).cam_from_world);
    next = 1;
  } else {
    anchor_center = ProjectionCenter(rec.images.at(*constant_used.begin()).cam_from_world);
  }
  if (next < variable.size()) fixed_component[variable[next]] = ScaleComponent(rec.images.at(variable[next]), anchor_center);
  return fixed_component;
}

// A dense Schur solve of n variable images factors with LAPACK (dense_lapack_min_images).
bool DenseUsesLapack(const CeresBundleAdjustmentOptions& o, size_t n) {
  return o.dense_lapack_min_images > 0 && n >= static_cast<size_t>(o.dense_lapack_min_images) &&
         ceres::IsDenseLinearAlgebraLibraryTypeAvailable(ceres::LAPACK);
}

BASolver CeresBundleAdjuster::ChooseSolver(const BundleAdjustmentConfig& config, const Reconstruction& rec,
                                           BundleAdjustmentSummary* summary) const {
  const CeresBundleAdjustmentOptions& o = options_.ceres;
  if (o.solver != BASolver::kAuto) return o.solver;
  const int n = static_cast<int>(config.variable_images.size());
  if (n <= o.dense_max_images) return BASolver::kDenseSchur;
  if (n <= o.sparse_max_images) {
    summary->covisibility = CovisibilityDensity(rec, config.variable_images);
    if (n <= o.covisible_dense_max_images) {
      const double dense_min =
          DenseUsesLapack(o, static_cast<size_t>(n)) ? o.lapack_dense_min_covisibility : o.dense_min_covisibility;
      if (summary->covisibility >= dense_min) return BASolver::kDenseSchur;
    } else if (summary->covisibility >= o.iterative_min_covisibility) {
      return BASolver::kIterativeSchur;
    }
    return BASolver::kSparseSchur;
  }
  return BASolver::kIterativeSchur;
}

void CeresBundleAdjuster::SetSolverOptions(BASolver choice, size_t num_variable_images, ceres::Solver::Options* solver,
                                           BundleAdjustmentSummary* summary) const {
  switch (choice) {
    case BASolver::kDenseSchur:
      solver->linear_solver_type = ceres::DENSE_SCHUR;
      summary->solver = "DENSE_SCHUR";
      summary->dense_library = "EIGEN";
      if (DenseUsesLapack(options_.ceres, num_variable_images)) {
        solver->dense_linear_algebra_library_type = ceres::LAPACK;
        summary->dense_library = "LAPACK";
      }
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
