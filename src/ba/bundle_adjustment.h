// Bundle adjustment behind a solver-agnostic interface (paper Eq. 1). The mapper and the
// merging layer describe *what* to optimise (a BundleAdjustmentConfig) and call the adjuster
// MakeBundleAdjuster builds for options.backend; the Ceres backends are the implementations,
// another solver plugs in by implementing BundleAdjuster and adding one line to ba/backends.cc.
// The residual is the templated Brown projection of geometry/camera.h.
#pragma once

#include <memory>
#include <set>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/fields.h"
#include "core/types.h"
#include "scene/scene.h"

namespace psfm {

enum class LossType { kTrivial, kHuber, kCauchy };
enum class BASolver { kAuto, kSparseSchur, kIterativeSchur, kDenseSchur };
constexpr int EnumCount(LossType) { return 3; }  // values are 0 .. count - 1 (JSON range check)
constexpr int EnumCount(BASolver) { return 4; }

// Settings of the Ceres backends only ("ceres", "ceres_iterative"; ba/bundle_adjustment.cc).
struct CeresBundleAdjustmentOptions {
  // kAuto picks by the number N of variable images and their covisibility density d (see
  // CovisibilityDensity): dense Schur if N <= dense_max_images, or if N <= covisible_dense_max_images
  // and d >= dense_min_covisibility (lapack_dense_min_covisibility when LAPACK factors it);
  // iterative Schur if N > covisible_dense_max_images and d >= iterative_min_covisibility; else
  // sparse Schur (SuiteSparse) if N <= sparse_max_images; else iterative Schur. Measured with
  // bench/ba_solver_bench on synthetic blocks: dense (Eigen) took 0.65-0.8x the time of sparse at
  // d = 0.33-1.0 (93-780 images) and 1.45x at d = 0.06 (990 nadir).
  // Iterative Schur (Schur-Jacobi) on the 2,016-image nadir block's final BA: 42 s per iteration,
  // against 6.6 s for sparse Schur (session 13; until then the limit was 1,000 images and that
  // BA took 632 of the run's 905 s).
  BASolver solver = BASolver::kAuto;
  int sparse_max_images = 5000;
  int dense_max_images = 25;
  int covisible_dense_max_images = 1200;  // 7200^2 doubles: ~0.4 GB reduced camera matrix
  double dense_min_covisibility = 0.2;
  // A camera graph too large for dense Schur but this densely covisible fills in the sparse
  // Cholesky factor: on the 1,995-image oblique block (d = 0.28) 3 LM iterations took 100 s with
  // sparse, 153 s with dense and 19.3 s with iterative Schur (bench/ba_solver_bench, session 17),
  // while on the 2,016-image nadir block (d = 0.03) iterative was 6.4x slower than sparse.
  double iterative_min_covisibility = 0.2;  // above 1: never (sparse Schur up to sparse_max_images)
  // Fixed-intrinsics reprojection residuals (the default BA) with hand-derived Jacobians
  // (AnalyticFixedCameraCost, cost_functions.h) instead of automatic differentiation; false
  // restores the autodiff functors, the reference the analytic ones are tested against.
  bool analytic_jacobians = true;
  // Levenberg-Marquardt's first trust-region radius (Ceres' default 1e4: damping 1e-4 of the
  // Jacobi-scaled diagonal). The radius grows at most 3x per successful step, so the first
  // iterations barely move a block's low-frequency bend, whose cost is tiny against its step:
  // the 4,020-image nadir block's final BA stopped at 9 iterations (relative cost change 1e-5)
  // with centre RMSE 0.586 GSD, 3 more iterations moved it to 0.58 and 6 to 0.51 at radius 1e4,
  // 3 to 0.42 (the optimum, 57 iterations at tolerance 1e-10) at 1e8 (session 16).
  // A rejected step divides the radius by 2, 4, 8, ...: a poor start costs a few solves.
  double initial_trust_region_radius = 1e4;
  // Dense Schur with at least this many variable images factors the reduced camera matrix with
  // LAPACK (OpenBLAS, num_threads threads) instead of Eigen (one thread); 0: always Eigen. On the
  // 780-image oblique block's reference BA (7 iterations, 2 threads) 34.4 / 36.5 s with Eigen,
  // 24.6 / 21.1 s with LAPACK, the same result to 1e-11 px; at 93 images 1.43 / 1.39 s (1 thread):
  // no gain below a few hundred images (session 21). Without LAPACK in Ceres: Eigen.
  int dense_lapack_min_images = 200;
  // With LAPACK (N >= dense_lapack_min_images, LAPACK in Ceres) dense Schur already from this
  // density (instead of dense_min_covisibility): reference BA of the nadir blocks' final models,
  // 2 threads, sparse / dense-LAPACK: 300 images (d = 0.17) 6.9, 5.7 / 4.2, 5.0 s; 500 images
  // (d = 0.11) 11.4, 11.3 / 9.1, 8.9 s; 990 images (d = 0.058) 20.3, 18.4 / 22.7, 21.5 s (session 21).
  double lapack_dense_min_covisibility = 0.1;
  void Check() const;                     // throws InputError naming the bad field
};

// The field list (core/fields.h): job-spec JSON, reuse key, round-trip test.
PSFM_VISIT_FIELDS(CeresBundleAdjustmentOptions) {
  PSFM_FIELD(solver);
  PSFM_FIELD(sparse_max_images);
  PSFM_FIELD(dense_max_images);
  PSFM_FIELD(covisible_dense_max_images);
  PSFM_FIELD(dense_min_covisibility);
  PSFM_FIELD(iterative_min_covisibility);
  PSFM_FIELD(analytic_jacobians);
  PSFM_FIELD(initial_trust_region_radius);
  PSFM_FIELD(dense_lapack_min_images);
  PSFM_FIELD(lapack_dense_min_covisibility);
}

// What to solve and when to stop, for any backend; `backend` names the solver (MakeBundleAdjuster).
struct BundleAdjustmentOptions {
  std::string backend = "ceres";     // a name of BundleAdjusterBackendNames()
  LossType loss = LossType::kCauchy;
  double loss_scale_px = 1.0;        // robust-loss scale, pixels
  bool refine_intrinsics = false;    // intrinsics fixed by default (the paper); true refines one
                                     // focal length (fy / fx of the camera kept), k1 and k2 of every
                                     // camera not in config.constant_cameras (k3, p1, p2 stay fixed;
                                     // scheduling and bounds: mapper/self_calibration.h)
  bool refine_principal_point = false;  // with refine_intrinsics: cx, cy variable too
  int max_iterations = 50;           // solver iterations (global BA; the mapper sets its local BA)
  double function_tolerance = 1e-6;  // relative cost change that stops the solver
  double parameter_tolerance = 1e-8; // relative step that stops the solver (dimensionless)
  int num_threads = 1;               // solver threads; <= 0: all cores
  CeresBundleAdjustmentOptions ceres;  // used by the Ceres backends
  void Check() const;                // throws InputError naming the bad field
};

// The field list (core/fields.h): job-spec JSON, reuse key, round-trip test.
PSFM_VISIT_FIELDS(BundleAdjustmentOptions) {
  PSFM_FIELD(backend);
  PSFM_FIELD(loss);
  PSFM_FIELD(loss_scale_px);
  PSFM_FIELD(refine_intrinsics);
  PSFM_FIELD(refine_principal_point);
  PSFM_FIELD(max_iterations);
  PSFM_FIELD(function_tolerance);
  PSFM_FIELD(parameter_tolerance);
  PSFM_FIELD(num_threads);
  PSFM_FIELD(ceres);
}

// Absolute constraints (paper section IV-E.2), optional for any BA: they fix the datum in a
// metric frame instead of the gauge. All coordinates are in the reconstruction's frame.
struct ControlPointObservation {
  image_t image_id = kInvalidImageId;
  Eigen::Vector2d xy = Eigen::Vector2d::Zero();  // pixels
};

// A ground control point: an extra 3D point with its own image observations (reprojection
// residuals, no robust loss) and, when has_prior, a position prior (X - prior_xyz) / sigma per
// axis. xyz is a variable (in: initial value, out: adjusted); without a prior and with fewer
// than 2 observations it is held constant.
struct ControlPointConstraint {
  std::vector<ControlPointObservation> observations;  // observations in images of the problem count
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero();      // metres
  bool has_prior = true;
  Eigen::Vector3d prior_xyz = Eigen::Vector3d::Zero();              // surveyed, metres
  Eigen::Vector3d prior_sigma_m = Eigen::Vector3d::Constant(0.02);  // per axis, metres
};

// A camera-centre prior (GPS): (C - center) / sigma per axis with C = -R^T t; applied when the
// image is variable and has observations in the problem (a lone pose has a free rotation).
struct CameraCenterPrior {
  image_t image_id = kInvalidImageId;
  Eigen::Vector3d center = Eigen::Vector3d::Zero();          // metres
  Eigen::Vector3d sigma_m = Eigen::Vector3d::Constant(3.0);  // per axis, metres
};

struct BundleAdjustmentPriors {
  std::vector<ControlPointConstraint>* control_points = nullptr;  // xyz updated in place; may be null
  std::vector<CameraCenterPrior> camera_centers;
  // Fewer applied priors (control-point priors + applied camera-centre priors) than this: the
  // problem has no datum and is not solved (success = false, message "no datum: ...").
  size_t min_num_priors = 0;
};

// Which parameters are variable. Images not listed are not part of the problem; points are
// the ones observed by listed images (or listed explicitly).
struct BundleAdjustmentConfig {
  std::set<image_t> variable_images;   // pose optimised
  std::set<image_t> constant_images;   // pose held fixed, residuals included
  std::set<point3D_t> constant_points; // held fixed
  std::set<camera_t> constant_cameras; // intrinsics held fixed even with refine_intrinsics
  // Gauge: when no image is constant, the first variable image's pose is fixed and the
  // translation component of the second with the largest baseline coordinate is fixed.
  // With one constant image, one translation component of the first variable image is fixed
  // (the scale about the constant image); with two or more constant images nothing is fixed.
  bool fix_gauge = true;
  // Local-BA mode: points are only those observed by variable_images, and their observations
  // in every other registered image of the reconstruction enter with the pose held constant
  // (constant_images are then implied and may stay empty).
  bool points_of_variable_images_only = false;
  // Points with fewer observations in the problem's images are left out (absolute BA: 2).
  size_t min_point_observations = 1;
  BundleAdjustmentPriors priors;  // none by default
};

struct BundleAdjustmentSummary {
  bool success = false;
  double initial_rmse_px = 0;   // sqrt(mean squared residual norm) over the observations, px
  double final_rmse_px = 0;
  int num_iterations = 0;
  size_t num_residuals = 0;
  double time_s = 0;
  std::string message;
  size_t num_variable_images = 0;
  size_t num_constant_images = 0;  // images whose residuals enter with a constant pose
  size_t num_points = 0;
  std::string solver;              // linear solver used
  std::string dense_library;       // DENSE_SCHUR: "LAPACK" or "EIGEN" (dense_lapack_min_images)
  double covisibility = -1;        // CovisibilityDensity of the variable images (-1: not computed)
};

class BundleAdjuster {
 public:
  virtual ~BundleAdjuster() = default;
  virtual BundleAdjustmentSummary Solve(const BundleAdjustmentConfig& config, Reconstruction* rec) = 0;
};

// The adjuster of options.backend: the one factory every BA call site uses. A backend is a
// BundleAdjuster implementation plus one line in the table of ba/backends.cc.
std::unique_ptr<BundleAdjuster> MakeBundleAdjuster(const BundleAdjustmentOptions& options);
std::vector<std::string> BundleAdjusterBackendNames();

// The backends of the table: Ceres with options.ceres.solver ("ceres"), and Ceres with
// iterative Schur + Schur-Jacobi whatever the problem size ("ceres_iterative").
std::unique_ptr<BundleAdjuster> MakeCeresBundleAdjuster(const BundleAdjustmentOptions& options);
std::unique_ptr<BundleAdjuster> MakeCeresIterativeBundleAdjuster(const BundleAdjustmentOptions& options);

// Fraction of the pairs of `images` that observe a common 3D point (0..1; 0 with < 2 images):
// the share of non-zero 6x6 blocks in BA's reduced camera system, which decides whether a
// dense or a sparse Cholesky factorisation of it is faster.
double CovisibilityDensity(const Reconstruction& rec, const std::set<image_t>& images);

// Convenience: global BA over all registered images (gauge fixed), the schedule's and the
// merge's final step.
BundleAdjustmentSummary GlobalBundleAdjust(const BundleAdjustmentOptions& options, Reconstruction* rec);

}  // namespace psfm
