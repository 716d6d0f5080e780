#include "ba/bundle_adjustment.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <set>
#include <array>
#include <cmath>
#include <iostream>
#include <memory>
#include <random>
#include <vector>

#include <ceres/gradient_checker.h>
#include <ceres/manifold.h>
#include <ceres/product_manifold.h>

#include "ba/cost_functions.h"
#include "core/blas_threads.h"
#include "core/check.h"
#include "core/random.h"
#include "testing/scene_synthetic.h"

namespace psfm {
namespace {

// Ground-truth scene with noisy observations (0.5 px) and true points.
testing::MapperScene Scene() {
  testing::MapperSceneOptions o;
  o.num_points = 400;
  return testing::MakeMapperScene(o);
}

// Perturbs every point by ~0.3 m and every pose but the first by ~0.2 deg / 0.2 m.
void Perturb(Reconstruction* rec, uint64_t seed) {
  Rng rng = MakeRng(seed);
  std::normal_distribution<double> n(0, 1);
  for (auto& [id, p] : rec->points3D) p.xyz += 0.3 * Eigen::Vector3d(n(rng), n(rng), n(rng));
  for (auto& [id, image] : rec->images) {
    if (id == rec->images.begin()->first) continue;
    const Eigen::Vector3d c = ProjectionCenter(image.cam_from_world) + 0.2 * Eigen::Vector3d(n(rng), n(rng), n(rng));
    image.cam_from_world.rotation =
        (image.cam_from_world.rotation * Eigen::AngleAxisd(0.0035 * n(rng), Eigen::Vector3d::UnitX())).normalized();
    image.cam_from_world.translation = -(image.cam_from_world.rotation * c);
  }
}

// The pose parameter block of the cost functors: quaternion (x, y, z, w), translation.
std::array<double, kPoseSize> PoseBlock(const Eigen::Quaterniond& q, const Eigen::Vector3d& t) {
  return {q.x(), q.y(), q.z(), q.w(), t.x(), t.y(), t.z()};
}

TEST(ReprojectionErrorCost, JacobianMatchesNumericDifferentiation) {
  const Camera camera = testing::MakeMapperScene({}).truth.cameras.at(1);
  std::unique_ptr<ceres::CostFunction> cost(ReprojectionErrorCost::Create(Eigen::Vector2d(400, 300)));
  Eigen::Quaterniond q = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()));
  Eigen::Vector3d t(0.5, -0.2, 4), x(0.3, 0.1, 2);
  std::array<double, kNumBrownParams> params = camera.params;
  const std::array<double, kPoseSize> pose = PoseBlock(q, t);
  ceres::ProductManifold<ceres::EigenQuaternionManifold, ceres::EuclideanManifold<3>> pose_manifold;
  std::vector<const ceres::Manifold*> manifolds = {&pose_manifold, nullptr, nullptr};
  ceres::NumericDiffOptions numeric;
  ceres::GradientChecker checker(cost.get(), &manifolds, numeric);
  ceres::GradientChecker::ProbeResults results;
  const double* blocks[] = {pose.data(), x.data(), params.data()};
  EXPECT_TRUE(checker.Probe(blocks, 1e-7, &results)) << results.error_log;
}

TEST(ReprojectionErrorConstantPoseCost, AgreesWithFullCost) {
  const Camera camera = testing::MakeMapperScene({}).truth.cameras.at(1);
  const Eigen::Quaterniond q(Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitY()));
  const Eigen::Vector3d t(0.1, 0.2, 3), x(0.4, -0.3, 1.5);
  const Eigen::Vector2d obs(510, 380);
  double r1[2], r2[2];
  const ReprojectionErrorCost full(obs);
  const ReprojectionErrorConstantPoseCost constant_pose(q, t, obs);
  full(PoseBlock(q, t).data(), x.data(), camera.params.data(), r1);
  constant_pose(x.data(), camera.params.data(), r2);
  EXPECT_NEAR(r1[0], r2[0], 1e-9);
  EXPECT_NEAR(r1[1], r2[1], 1e-9);
}

// Residuals and Jacobians of a cost, both block pointers given.
void EvaluateCost(const ceres::CostFunction& cost, const std::vector<const double*>& blocks, double* residuals,
                  std::vector<std::vector<double>>* jacobians) {
  jacobians->clear();
  std::vector<double*> pointers;
  for (int size : cost.parameter_block_sizes()) {
    jacobians->emplace_back(2 * size, 0.0);
    pointers.push_back(jacobians->back().data());
  }
  ASSERT_TRUE(cost.Evaluate(blocks.data(), residuals, pointers.data()));
}

// The hand-derived Jacobians equal the automatic ones to rounding, with every Brown term on,
// a quaternion that is not exactly unit (Ceres evaluates off the sphere between steps) and
// points near the image corners; residuals alone (no Jacobian requested) agree too.
TEST(AnalyticFixedCameraCost, EqualsAutomaticDifferentiation) {
  const double params[kNumBrownParams] = {1400, 1395, 810, 590, -0.08, 0.03, -0.004, 0.0007, -0.0005};
  Rng rng = MakeRng(5);
  std::normal_distribution<double> n(0, 1);
  double max_rel = 0;
  for (int trial = 0; trial < 200; ++trial) {
    Eigen::Quaterniond q(Eigen::AngleAxisd(0.5 * n(rng), Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized()));
    q.coeffs() *= 1 + 1e-3 * n(rng);
    const Eigen::Vector3d t(n(rng), n(rng), 5 + n(rng));
    // A world point that lands inside the frame (normalized coordinates up to about +-0.6).
    const Eigen::Vector3d cam(0.6 * (2 * std::uniform_real_distribution<double>(0, 1)(rng) - 1),
                              0.45 * (2 * std::uniform_real_distribution<double>(0, 1)(rng) - 1), 1.0);
    const Eigen::Vector3d x = q.normalized().inverse() * (cam * (8 + 4 * n(rng) * n(rng)) - t);
    const Eigen::Vector2d obs(800 + 300 * n(rng), 600 + 200 * n(rng));
    std::unique_ptr<ceres::CostFunction> automatic(ReprojectionErrorFixedCameraCost::Create(params, obs));
    const AnalyticFixedCameraCost analytic(params, obs);
    const std::array<double, kPoseSize> pose = PoseBlock(q, t);
    const std::vector<const double*> blocks = {pose.data(), x.data()};
    double ra[2], rb[2], rc[2];
    std::vector<std::vector<double>> ja, jb;
    EvaluateCost(*automatic, blocks, ra, &ja);
    EvaluateCost(analytic, blocks, rb, &jb);
    ASSERT_TRUE(analytic.Evaluate(blocks.data(), rc, nullptr));
    for (int i = 0; i < 2; ++i) {
      EXPECT_NEAR(ra[i], rb[i], 1e-9 * (1 + std::abs(ra[i])));
      EXPECT_EQ(rb[i], rc[i]);
    }
    for (size_t b = 0; b < ja.size(); ++b)
      for (size_t k = 0; k < ja[b].size(); ++k) {
        const double rel = std::abs(ja[b][k] - jb[b][k]) / (1 + std::abs(ja[b][k]));
        max_rel = std::max(max_rel, rel);
        ASSERT_LT(rel, 1e-9) << "trial " << trial << " block " << b << " entry " << k;
      }
    // The constant-pose variant (the pose of a unit quaternion, as the BA keeps it).
    const Eigen::Quaterniond unit = q.normalized();
    std::unique_ptr<ceres::CostFunction> automatic_point(
        ReprojectionErrorConstantPoseFixedCameraCost::Create(unit, t, params, obs));
    const AnalyticConstantPoseFixedCameraCost analytic_point(unit, t, params, obs);
    EvaluateCost(*automatic_point, {x.data()}, ra, &ja);
    EvaluateCost(analytic_point, {x.data()}, rb, &jb);
    for (int i = 0; i < 2; ++i) EXPECT_NEAR(ra[i], rb[i], 1e-9 * (1 + std::abs(ra[i])));
    for (size_t k = 0; k < 6; ++k) ASSERT_NEAR(ja[0][k], jb[0][k], 1e-9 * (1 + std::abs(ja[0][k]))) << trial;
  }
  std::cout << "largest relative Jacobian difference " << max_rel << "\n";
}

// The BA with analytic Jacobians reaches the optimum of the autodiff one.
TEST(CeresBundleAdjuster, AnalyticJacobiansReachTheSameOptimum) {
  const testing::MapperScene scene = Scene();
  Reconstruction ra = scene.truth, rb = scene.truth;
  Perturb(&ra, 3);
  Perturb(&rb, 3);
  BundleAdjustmentOptions options;
  options.function_tolerance = 1e-12;
  options.parameter_tolerance = 1e-14;
  options.max_iterations = 100;
  const BundleAdjustmentSummary sa = GlobalBundleAdjust(options, &ra);
  options.ceres.analytic_jacobians = false;
  const BundleAdjustmentSummary sb = GlobalBundleAdjust(options, &rb);
  ASSERT_TRUE(sa.success && sb.success);
  EXPECT_NEAR(sa.final_rmse_px, sb.final_rmse_px, 1e-9);
  EXPECT_LT(testing::AlignedCenterRmse(ra, rb), 1e-7);
  for (const auto& [id, p] : ra.points3D) ASSERT_LT((p.xyz - rb.points3D.at(id).xyz).norm(), 1e-6) << id;
}

TEST(CeresBundleAdjuster, PerturbedSceneConvergesToNoiseLevel) {
  const testing::MapperScene scene = Scene();
  Reconstruction rec = scene.truth;
  Perturb(&rec, 3);
  const Rigid3d first = rec.images.begin()->second.cam_from_world;
  BundleAdjustmentOptions options;
  options.loss = LossType::kHuber;
  const BundleAdjustmentSummary s = GlobalBundleAdjust(options, &rec);
  ASSERT_TRUE(s.success) << s.message;
  EXPECT_GT(s.initial_rmse_px, 5.0);
  // Residual norm of 2D Gaussian noise with sigma 0.5 px: RMSE ~ 0.5 * sqrt(2) = 0.71 px.
  EXPECT_LT(s.final_rmse_px, 0.75);
  EXPECT_GT(s.final_rmse_px, 0.5);
  // BA of the unperturbed scene reaches the same optimum: the centre error is the noise's.
  Reconstruction reference = scene.truth;
  GlobalBundleAdjust(options, &reference);
  std::cout << "centre RMSE vs truth " << testing::AlignedCenterRmse(scene.truth, rec) << " m, vs BA of truth "
            << testing::AlignedCenterRmse(reference, rec) << " m\n";
  EXPECT_LT(testing::AlignedCenterRmse(reference, rec), 0.005);
  EXPECT_LT(testing::AlignedCenterRmse(scene.truth, rec), 0.1);  // GSD 0.11 m
  // Gauge: the first pose did not move.
  EXPECT_TRUE(rec.images.begin()->second.cam_from_world.rotation.isApprox(first.rotation, 1e-12));
  EXPECT_TRUE(rec.images.begin()->second.cam_from_world.translation.isApprox(first.translation, 1e-12));
  // Intrinsics fixed by default.
  EXPECT_EQ(rec.cameras.at(1).params, scene.truth.cameras.at(1).params);
  EXPECT_EQ(s.num_variable_images, rec.images.size());
}

// A strip bent as a whole (z += k r^2 for the points and the camera centres, rotations kept) is
// locally almost consistent: its reprojection cost is tiny against the step that unbends it,
// the regime of a merged model's final BA. At Ceres' first trust-region radius (1e4) Levenberg-
// Marquardt damps that step until the radius has grown (3x per iteration) and a relative
// tolerance of 1e-5 stops it with 8% of the bend left (measured: 0.0127 of 0.156 m, 6
// iterations); radius 1e8 (the final BA's default) takes the Gauss-Newton step at once (0.0015 m,
// 5 iterations).
TEST(CeresBundleAdjuster, LargeFirstTrustRegionUnbendsABlock) {
  testing::MapperSceneOptions o;
  o.grid_x = 40;  // a long strip: its bend is the floppy mode
  o.grid_y = 2;
  o.spacing_m = 30;
  o.num_points = 3000;
  const testing::MapperScene scene = testing::MakeMapperScene(o);
  BundleAdjustmentOptions options;
  options.function_tolerance = 1e-12;
  options.parameter_tolerance = 1e-14;
  options.max_iterations = 100;
  Reconstruction optimum = scene.truth;
  GlobalBundleAdjust(options, &optimum);
  const Eigen::Vector2d mid(0.5 * (o.grid_x - 1) * o.spacing_m, 0.5 * (o.grid_y - 1) * o.spacing_m);
  const double k = 0.5 / mid.squaredNorm();  // 0.5 m (4.5 GSD) at the corners
  auto bend = [&](Eigen::Vector3d x) {
    x.z() += k * (x.head<2>() - mid).squaredNorm();
    return x;
  };
  Reconstruction bent = optimum;
  for (auto& [id, p] : bent.points3D) p.xyz = bend(p.xyz);
  for (auto& [id, image] : bent.images)
    image.cam_from_world.translation = -(image.cam_from_world.rotation * bend(ProjectionCenter(image.cam_from_world)));
  const double start = testing::AlignedCenterRmse(optimum, bent);
  options.function_tolerance = 1e-5;
  double error[2];
  int iterations[2];
  for (int i = 0; i < 2; ++i) {
    Reconstruction rec = bent;
    options.ceres.initial_trust_region_radius = i == 0 ? 1e4 : 1e8;
    const BundleAdjustmentSummary s = GlobalBundleAdjust(options, &rec);
    ASSERT_TRUE(s.success) << s.message;
    error[i] = testing::AlignedCenterRmse(optimum, rec);
    iterations[i] = s.num_iterations;
  }
  std::cout << "centre RMSE to the optimum: start " << start << " m; radius 1e4 " << error[0] << " m ("
            << iterations[0] << " iterations), 1e8 " << error[1] << " m (" << iterations[1] << ")\n";
  EXPECT_LT(error[1], 0.02 * start);
  EXPECT_GT(error[0], 5 * error[1]);
}

TEST(CeresBundleAdjuster, GaugeFixesScaleOfSecondImage) {
  const testing::MapperScene scene = Scene();
  Reconstruction rec = scene.truth;
  Perturb(&rec, 4);
  BundleAdjustmentConfig config;
  config.variable_images = {1, 2, 3};
  const Eigen::Vector3d c1 = ProjectionCenter(rec.images.at(1).cam_from_world);
  const Image& second = rec.images.at(2);
  const Eigen::Vector3d b = second.cam_from_world.rotation * (c1 - ProjectionCenter(second.cam_from_world));
  int k = 0;
  b.cwiseAbs().maxCoeff(&k);
  const double before = second.cam_from_world.translation[k];
  const Eigen::Vector3d t_before = second.cam_from_world.translation;
  MakeCeresBundleAdjuster({})->Solve(config, &rec);
  EXPECT_EQ(rec.images.at(2).cam_from_world.translation[k], before);
  EXPECT_GT((rec.images.at(2).cam_from_world.translation - t_before).norm(), 1e-4);  // the rest moved
}

TEST(CeresBundleAdjuster, ConstantImagesAndPointsStayFixed) {
  const testing::MapperScene scene = Scene();
  Reconstruction rec = scene.truth;
  Perturb(&rec, 5);
  BundleAdjustmentConfig config;
  for (const auto& [id, image] : rec.images) (id <= 4 ? config.constant_images : config.variable_images).insert(id);
  const point3D_t fixed_point = rec.points3D.begin()->first;
  config.constant_points = {fixed_point};
  const Reconstruction before = rec;
  const BundleAdjustmentSummary s = MakeCeresBundleAdjuster({})->Solve(config, &rec);
  ASSERT_TRUE(s.success);
  EXPECT_EQ(s.num_constant_images, 4u);
  for (image_t id : config.constant_images) {
    EXPECT_EQ(rec.images.at(id).cam_from_world.translation, before.images.at(id).cam_from_world.translation);
    EXPECT_EQ(rec.images.at(id).cam_from_world.rotation.coeffs(), before.images.at(id).cam_from_world.rotation.coeffs());
  }
  EXPECT_EQ(rec.points3D.at(fixed_point).xyz, before.points3D.at(fixed_point).xyz);
  EXPECT_LT(s.final_rmse_px, 0.8 * s.initial_rmse_px);
}

TEST(CeresBundleAdjuster, LocalModeHoldsOtherObservingImagesConstant) {
  const testing::MapperScene scene = Scene();
  Reconstruction rec = scene.truth;
  Perturb(&rec, 6);
  BundleAdjustmentConfig config;
  config.variable_images = {5, 6};
  config.points_of_variable_images_only = true;
  const Reconstruction before = rec;
  const BundleAdjustmentSummary s = MakeCeresBundleAdjuster({})->Solve(config, &rec);
  ASSERT_TRUE(s.success);
  EXPECT_GE(s.num_constant_images, 2u);
  for (const auto& [id, image] : rec.images) {
    if (!config.variable_images.count(id)) {
      EXPECT_EQ(image.cam_from_world.translation, before.images.at(id).cam_from_world.translation);
    }
  }
  EXPECT_NE(rec.images.at(5).cam_from_world.translation, before.images.at(5).cam_from_world.translation);
}

TEST(CeresBundleAdjuster, RefineIntrinsicsRecoversFocal) {
  const testing::MapperScene scene = Scene();
  Reconstruction rec = scene.truth;
  rec.cameras.at(1).params[kFx] *= 1.01;
  rec.cameras.at(1).params[kFy] *= 1.01;
  BundleAdjustmentOptions options;
  options.refine_intrinsics = true;
  BundleAdjustmentConfig config;
  for (const auto& [id, image] : rec.images) config.variable_images.insert(id);
  // Fix the points: the scale/focal ambiguity of a near-planar scene is then removed.
  for (const auto& [id, p] : rec.points3D) config.constant_points.insert(id);
  config.fix_gauge = false;
  const BundleAdjustmentSummary s = MakeCeresBundleAdjuster(options)->Solve(config, &rec);
  ASSERT_TRUE(s.success) << s.message;
  // Focal and camera height are only weakly separable over 10 m of relief: 909 -> ~897 px.
  EXPECT_NEAR(rec.cameras.at(1).params[kFx], scene.truth.cameras.at(1).params[kFx], 5.0);
  EXPECT_LT(s.final_rmse_px, 0.75);
  // Only fx, fy, k1, k2 are refined.
  for (int k : {kCx, kCy, kK3, kP1, kP2}) EXPECT_EQ(rec.cameras.at(1).params[k], scene.truth.cameras.at(1).params[k]) << k;
}

TEST(CeresBundleAdjuster, SolversAgree) {
  const testing::MapperScene scene = Scene();
  for (BASolver solver : {BASolver::kDenseSchur, BASolver::kSparseSchur, BASolver::kIterativeSchur}) {
    Reconstruction rec = scene.truth;
    Perturb(&rec, 7);
    BundleAdjustmentOptions options;
    options.ceres.solver = solver;
    const BundleAdjustmentSummary s = GlobalBundleAdjust(options, &rec);
    EXPECT_TRUE(s.success) << s.solver;
    EXPECT_LT(s.final_rmse_px, 0.75) << s.solver;
  }
}

// Dense Schur factors with LAPACK (OpenBLAS) from dense_lapack_min_images variable images on,
// with Eigen below: the same optimum, and OpenBLAS's thread count is the BA's during the solve
// and restored after it.
TEST(CeresBundleAdjuster, DenseLapackReachesTheEigenOptimum) {
  const testing::MapperScene scene = Scene();
  auto solve = [&scene](int lapack_min, int threads, Reconstruction* rec) {
    *rec = scene.truth;
    Perturb(rec, 7);
    BundleAdjustmentOptions options;
    options.ceres.solver = BASolver::kDenseSchur;
    options.ceres.dense_lapack_min_images = lapack_min;
    options.num_threads = threads;
    return GlobalBundleAdjust(options, rec);
  };
  const int n = static_cast<int>(scene.truth.images.size());
  const int blas_before = BlasThreads();
  Reconstruction eigen, lapack, below;
  EXPECT_EQ(solve(0, 2, &eigen).dense_library, "EIGEN");      // 0: never
  EXPECT_EQ(solve(n + 1, 2, &below).dense_library, "EIGEN");  // fewer variable images
  const BundleAdjustmentSummary s = solve(n, 2, &lapack);     // inclusive
  EXPECT_EQ(s.solver, "DENSE_SCHUR");
  EXPECT_EQ(s.dense_library, "LAPACK");
  EXPECT_TRUE(s.success);
  EXPECT_LT(s.final_rmse_px, 0.75);
  EXPECT_EQ(BlasThreads(), blas_before);
  for (const auto& [id, image] : eigen.images) {
    EXPECT_LT((ProjectionCenter(image.cam_from_world) - ProjectionCenter(lapack.images.at(id).cam_from_world)).norm(), 1e-8);
    EXPECT_LT((ProjectionCenter(image.cam_from_world) - ProjectionCenter(below.images.at(id).cam_from_world)).norm(), 1e-8);
  }
  {
    const ScopedBlasThreads one(1);
    EXPECT_EQ(BlasThreads(), 1);
    const ScopedBlasThreads untouched(0);
    EXPECT_EQ(BlasThreads(), 1);
  }
  EXPECT_EQ(BlasThreads(), blas_before);
  BundleAdjustmentOptions bad;
  bad.ceres.dense_lapack_min_images = -1;
  EXPECT_THROW(bad.Check(), InputError);
}

// A copy of `rec` whose points and images are allocated in ascending or descending id order,
// with allocations in between.
Reconstruction AllocatedInOrder(const Reconstruction& rec, bool descending) {
  Reconstruction copy;
  copy.cameras = rec.cameras;
  std::vector<std::unique_ptr<std::vector<char>>> spacers;
  std::vector<point3D_t> point_ids;
  for (const auto& [id, p] : rec.points3D) point_ids.push_back(id);
  std::sort(point_ids.begin(), point_ids.end());
  if (descending) std::reverse(point_ids.begin(), point_ids.end());
  spacers.reserve(rec.points3D.size() + rec.images.size());
  copy.points3D.reserve(rec.points3D.size());  // no rehash: no freed bucket arrays to reuse
  for (point3D_t id : point_ids) {
    spacers.push_back(std::make_unique<std::vector<char>>(16 + id % 97));
    copy.points3D.emplace(id, rec.points3D.at(id));
  }
  std::vector<image_t> image_ids;
  for (const auto& [id, image] : rec.images) image_ids.push_back(id);
  std::sort(image_ids.begin(), image_ids.end());
  if (descending) std::reverse(image_ids.begin(), image_ids.end());
  for (image_t id : image_ids) {
    spacers.push_back(std::make_unique<std::vector<char>>(64));
    copy.images.emplace(id, rec.images.at(id));
  }
  return copy;
}

// The share of consecutive point ids whose points lie at ascending addresses.
double AscendingAddressShare(const Reconstruction& rec) {
  std::vector<point3D_t> ids;
  for (const auto& [id, p] : rec.points3D) ids.push_back(id);
  std::sort(ids.begin(), ids.end());
  size_t ascending = 0;
  for (size_t i = 1; i < ids.size(); ++i) ascending += &rec.points3D.at(ids[i - 1]) < &rec.points3D.at(ids[i]);
  return ids.size() < 2 ? 0 : static_cast<double>(ascending) / (ids.size() - 1);
}

// Ceres sorts the blocks of each group of the elimination ordering (points, then poses and
// cameras) by address; the solve stages every block in one array in id order
// (StagedParameters), so it does not depend on where the reconstruction's nodes live. The
// jobs' thread-count determinism rests on this.
TEST(CeresBundleAdjuster, ResultDoesNotDependOnHeapAddresses) {
  const testing::MapperScene scene = Scene();
  Reconstruction start = scene.truth;
  Perturb(&start, 11);
  for (BASolver solver : {BASolver::kDenseSchur, BASolver::kSparseSchur}) {
    BundleAdjustmentOptions options;
    options.ceres.solver = solver;
    options.refine_intrinsics = true;
    // Not copies of one another: a copy of a hash map allocates its nodes in iteration order.
    Reconstruction ra = AllocatedInOrder(start, false), rb = AllocatedInOrder(start, true);
    ASSERT_GT(AscendingAddressShare(ra), 0.8);
    ASSERT_LT(AscendingAddressShare(rb), 0.45);
    const BundleAdjustmentSummary sa = GlobalBundleAdjust(options, &ra);
    const BundleAdjustmentSummary sb = GlobalBundleAdjust(options, &rb);
    ASSERT_TRUE(sa.success && sb.success) << sa.solver;
    EXPECT_EQ(sa.num_iterations, sb.num_iterations) << sa.solver;
    EXPECT_EQ(sa.final_rmse_px, sb.final_rmse_px) << sa.solver;
    EXPECT_EQ(ra.cameras.at(1).params, rb.cameras.at(1).params) << sa.solver;
    for (const auto& [id, p] : ra.points3D) ASSERT_EQ(p.xyz, rb.points3D.at(id).xyz) << sa.solver << " point " << id;
    for (const auto& [id, image] : ra.images) {
      EXPECT_EQ(image.cam_from_world.rotation.coeffs(), rb.images.at(id).cam_from_world.rotation.coeffs()) << id;
      EXPECT_EQ(image.cam_from_world.translation, rb.images.at(id).cam_from_world.translation) << id;
    }
  }
}

TEST(CovisibilityDensity, CountsImagePairsSharingAPoint) {
  Reconstruction rec;
  auto add_point = [&rec](point3D_t id, std::vector<image_t> images) {
    Point3D& p = rec.points3D[id];
    for (image_t image : images) p.track.push_back(TrackElement{image, 0});
  };
  add_point(1, {1, 2});
  add_point(2, {2, 3});
  add_point(3, {2, 1});  // the same pair again
  add_point(4, {4});
  EXPECT_DOUBLE_EQ(CovisibilityDensity(rec, {1, 2, 3, 4}), 2.0 / 6);  // 1-2, 2-3 of 6 pairs
  EXPECT_DOUBLE_EQ(CovisibilityDensity(rec, {1, 2, 4}), 1.0 / 3);     // 1-2 of 3
  EXPECT_DOUBLE_EQ(CovisibilityDensity(rec, {1, 3}), 0.0);
  EXPECT_DOUBLE_EQ(CovisibilityDensity(rec, {2}), 0.0);
}

TEST(CeresBundleAdjuster, AutoSolverFollowsSizeAndCovisibility) {
  const testing::MapperScene scene = Scene();
  auto solve = [&scene](BundleAdjustmentOptions options) {
    Reconstruction rec = scene.truth;
    return GlobalBundleAdjust(options, &rec);
  };
  BundleAdjustmentOptions o;
  EXPECT_EQ(solve(o).solver, "DENSE_SCHUR");  // few images
  EXPECT_EQ(solve(o).covisibility, -1);
  o.ceres.dense_max_images = 0;
  const BundleAdjustmentSummary covisible = solve(o);
  EXPECT_EQ(covisible.solver, "DENSE_SCHUR");
  EXPECT_EQ(covisible.covisibility, 1.0);  // every image of the scene sees every other
  o.ceres.dense_min_covisibility = 1.0;  // the threshold is inclusive
  EXPECT_EQ(solve(o).solver, "DENSE_SCHUR");
  o.ceres.covisible_dense_max_images = 0;  // too many images for dense, and covisible
  EXPECT_EQ(solve(o).solver, "ITERATIVE_SCHUR");
  o.ceres.iterative_min_covisibility = 1.0;  // inclusive too
  EXPECT_EQ(solve(o).solver, "ITERATIVE_SCHUR");
  o.ceres.iterative_min_covisibility = 1.01;  // above 1: off
  const BundleAdjustmentSummary sparse = solve(o);
  EXPECT_EQ(sparse.solver, "SPARSE_SCHUR");
  EXPECT_EQ(sparse.covisibility, 1.0);
  o.ceres.sparse_max_images = 1;
  EXPECT_EQ(solve(o).solver, "ITERATIVE_SCHUR");
  o.ceres.dense_min_covisibility = 1.5;
  EXPECT_THROW(o.Check(), InputError);
  o.ceres.dense_min_covisibility = 0.2;
  o.ceres.iterative_min_covisibility = -0.1;
  EXPECT_THROW(o.Check(), InputError);
}

// With LAPACK (from dense_lapack_min_images variable images) dense Schur starts at the lower
// lapack_dense_min_covisibility: a chain scene where each point keeps only its first two images
// (by id), so only consecutive images are covisible.
TEST(CeresBundleAdjuster, LapackLowersTheDenseCovisibility) {
  const testing::MapperScene scene = Scene();
  Reconstruction chain = scene.truth;
  std::set<image_t> ids;
  for (const auto& [id, image] : chain.images) ids.insert(id);
  std::vector<point3D_t> points;
  for (const auto& [id, p] : chain.points3D) points.push_back(id);
  for (point3D_t id : points) {
    std::vector<TrackElement> track = chain.points3D.at(id).track;
    std::sort(track.begin(), track.end(),
              [](const TrackElement& a, const TrackElement& b) { return a.image_id < b.image_id; });
    for (const TrackElement& e : track)
      if (chain.points3D.count(id) && e.image_id > track[0].image_id + 1)
        DeleteObservation(&chain, e.image_id, e.point2D_idx);
  }
  const double d = CovisibilityDensity(chain, ids);
  ASSERT_GT(d, 0.0);
  ASSERT_LT(d, 0.5);
  auto solve = [&chain](const BundleAdjustmentOptions& options) {
    Reconstruction rec = chain;
    return GlobalBundleAdjust(options, &rec);
  };
  BundleAdjustmentOptions o;
  o.ceres.dense_max_images = 0;
  o.ceres.dense_min_covisibility = 0.5;
  o.ceres.lapack_dense_min_covisibility = d;  // inclusive
  o.ceres.dense_lapack_min_images = static_cast<int>(ids.size());
  const BundleAdjustmentSummary lapack = solve(o);
  EXPECT_EQ(lapack.covisibility, d);
  EXPECT_EQ(lapack.solver, "DENSE_SCHUR");
  EXPECT_EQ(lapack.dense_library, "LAPACK");
  o.ceres.dense_lapack_min_images = static_cast<int>(ids.size()) + 1;  // too few images for LAPACK
  EXPECT_EQ(solve(o).solver, "SPARSE_SCHUR");
  o.ceres.dense_lapack_min_images = 0;  // never LAPACK
  EXPECT_EQ(solve(o).solver, "SPARSE_SCHUR");
  o.ceres.dense_lapack_min_images = 1;
  o.ceres.lapack_dense_min_covisibility = d + 1e-9;
  EXPECT_EQ(solve(o).solver, "SPARSE_SCHUR");
  o.ceres.lapack_dense_min_covisibility = 1.5;
  EXPECT_THROW(o.Check(), InputError);
}

TEST(CeresBundleAdjuster, EmptyProblemAndBadOptions) {
  Reconstruction rec;
  const BundleAdjustmentSummary s = GlobalBundleAdjust({}, &rec);
  EXPECT_FALSE(s.success);
  BundleAdjustmentOptions bad;
  bad.loss_scale_px = 0;
  EXPECT_THROW(bad.Check(), InputError);
  bad = {};
  bad.ceres.initial_trust_region_radius = 0;
  EXPECT_THROW(bad.Check(), InputError);
  EXPECT_THROW(MakeCeresBundleAdjuster(bad), InputError);
}

// The backend is one option: the table's names build their adjusters, others are refused.
TEST(MakeBundleAdjuster, BackendIsSelectedByName) {
  EXPECT_EQ(BundleAdjusterBackendNames(), (std::vector<std::string>{"ceres", "ceres_iterative"}));
  const testing::MapperScene scene = Scene();
  BundleAdjustmentOptions o;
  o.backend = "ceres_iterative";
  Reconstruction rec = scene.truth;
  const BundleAdjustmentSummary s = GlobalBundleAdjust(o, &rec);
  EXPECT_TRUE(s.success);
  EXPECT_EQ(s.solver, "ITERATIVE_SCHUR");
  EXPECT_LT(s.final_rmse_px, 0.75);
  o.backend = "no_such_backend";
  EXPECT_THROW(o.Check(), InputError);
  EXPECT_THROW(MakeBundleAdjuster(o), InputError);
}

}  // namespace
}  // namespace psfm
