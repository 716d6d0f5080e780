#include "geometry/triangulation.h"

#include <cstdio>

#include <gtest/gtest.h>

#include "core/check.h"
#include "core/random.h"

namespace psfm {
namespace {

// Camera at `center` looking down -z of the world (nadir), cam_from_world.
Rigid3d NadirCamera(const Eigen::Vector3d& center) {
  Rigid3d pose;
  pose.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()));
  pose.translation = -(pose.rotation * center);
  return pose;
}

Eigen::Vector2d Project(const Rigid3d& pose, const Eigen::Vector3d& X) {
  return (pose * X).hnormalized();
}

TEST(TriangulatePoint, ExactTwoView) {
  const std::vector<Rigid3d> poses = {NadirCamera({0, 0, 100}), NadirCamera({20, 0, 100})};
  const Eigen::Vector3d X(3, -4, 2);
  const std::vector<Eigen::Vector2d> x = {Project(poses[0], X), Project(poses[1], X)};
  const auto result = TriangulatePoint(poses, x, TriangulationOptions{});
  ASSERT_TRUE(result.has_value());
  EXPECT_LT((*result - X).norm(), 1e-9);
}

TEST(TriangulatePoint, NoisyMultiView) {
  Rng rng = MakeRng(3);
  std::normal_distribution<double> noise(0, 0.5 / 3000);  // 0.5 px at f = 3000 px
  std::vector<Rigid3d> poses;
  for (int i = 0; i < 6; ++i) poses.push_back(NadirCamera({10.0 * i, (i % 2) * 15.0, 100}));
  double sum_err = 0;
  const int n = 200;
  std::uniform_real_distribution<double> uni(-10, 10);
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector3d X(25 + uni(rng), 7 + uni(rng), uni(rng));
    std::vector<Eigen::Vector2d> x;
    for (const auto& p : poses) x.push_back(Project(p, X) + Eigen::Vector2d(noise(rng), noise(rng)));
    const auto result = TriangulatePoint(poses, x, TriangulationOptions{});
    ASSERT_TRUE(result.has_value());
    sum_err += (*result - X).norm();
  }
  // Expected depth error ~ Z^2 sigma / (f B) ~ 100^2 * 0.5 / (3000 * 50) = 0.03 m.
  EXPECT_LT(sum_err / n, 0.05);
}

TEST(TriangulatePoint, RefinementLowersReprojectionError) {
  const std::vector<Rigid3d> poses = {NadirCamera({0, 0, 100}), NadirCamera({30, 0, 100}), NadirCamera({0, 30, 90})};
  const Eigen::Vector3d X(10, 10, 5);
  std::vector<Eigen::Vector2d> x;
  const Eigen::Vector2d offsets[3] = {{3e-4, -1e-4}, {-2e-4, 2e-4}, {1e-4, 3e-4}};
  for (int i = 0; i < 3; ++i) x.push_back(Project(poses[i], X) + offsets[i]);
  auto reproj = [&](const Eigen::Vector3d& P) {
    double c = 0;
    for (int i = 0; i < 3; ++i) c += (Project(poses[i], P) - x[i]).squaredNorm();
    return c;
  };
  TriangulationOptions linear;
  linear.refine = false;
  const auto a = TriangulatePoint(poses, x, linear);
  const auto b = TriangulatePoint(poses, x, TriangulationOptions{});
  ASSERT_TRUE(a && b);
  // The refined point is the least-squares optimum: the gradient of the reprojection cost
  // (central differences) vanishes there, while it does not at the linear (DLT) point, whose
  // cost is measurably higher (measured: gradient 2.4e-7 -> 4e-15).
  auto gradient = [&](const Eigen::Vector3d& P) {
    Eigen::Vector3d g;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d h = 1e-4 * Eigen::Vector3d::Unit(k);
      g[k] = (reproj(P + h) - reproj(P - h)) / 2e-4;
    }
    return g;
  };
  const double grad_linear = gradient(*a).norm(), grad_refined = gradient(*b).norm();
  std::printf("cost %.4g -> %.4g, gradient %.3g -> %.3g\n", reproj(*a), reproj(*b), grad_linear, grad_refined);
  EXPECT_LT(grad_refined, 1e-3 * grad_linear);
  EXPECT_LT(reproj(*b), 0.999 * reproj(*a));  // measured: 0.25% lower
}

TEST(TriangulatePoint, ParallelRaysFail) {
  // Pure forward motion along the viewing ray of the point: zero triangulation angle.
  const std::vector<Rigid3d> poses = {NadirCamera({0, 0, 100}), NadirCamera({0, 0, 50})};
  const std::vector<Eigen::Vector2d> x = {{0, 0}, {0, 0}};
  EXPECT_FALSE(TriangulatePoint(poses, x, TriangulationOptions{}).has_value());
  // Identical cameras with identical observations.
  const std::vector<Rigid3d> same = {NadirCamera({0, 0, 100}), NadirCamera({0, 0, 100})};
  const std::vector<Eigen::Vector2d> y = {{0.1, 0.2}, {0.1, 0.2}};
  TriangulationOptions no_angle;
  no_angle.min_angle_deg = 0;
  EXPECT_FALSE(TriangulatePoint(same, y, no_angle).has_value());
}

TEST(TriangulatePoint, SmallAngleRejected) {
  const std::vector<Rigid3d> poses = {NadirCamera({0, 0, 100}), NadirCamera({1, 0, 100})};
  const Eigen::Vector3d X(0.5, 0, 0);  // angle ~ 0.57 deg
  const std::vector<Eigen::Vector2d> x = {Project(poses[0], X), Project(poses[1], X)};
  EXPECT_FALSE(TriangulatePoint(poses, x, TriangulationOptions{}).has_value());
  TriangulationOptions loose;
  loose.min_angle_deg = 0.5;
  EXPECT_TRUE(TriangulatePoint(poses, x, loose).has_value());
}

TEST(TriangulatePoint, PointBehindCamerasFail) {
  // Rays that meet behind both cameras (above them for nadir views).
  const std::vector<Rigid3d> poses = {NadirCamera({0, 0, 100}), NadirCamera({20, 0, 100})};
  const Eigen::Vector3d X(10, 0, 150);
  const Eigen::Vector3d p0 = poses[0] * X, p1 = poses[1] * X;
  ASSERT_LT(p0.z(), 0);
  const std::vector<Eigen::Vector2d> x = {p0.hnormalized(), p1.hnormalized()};
  EXPECT_FALSE(TriangulatePoint(poses, x, TriangulationOptions{}).has_value());
}

TEST(TriangulatePoint, ReprojectionErrorCheck) {
  const std::vector<Rigid3d> poses = {NadirCamera({0, 0, 100}), NadirCamera({20, 0, 100}), NadirCamera({0, 20, 100})};
  const Eigen::Vector3d X(5, 5, 0);
  std::vector<Eigen::Vector2d> x;
  for (const auto& p : poses) x.push_back(Project(p, X));
  x[2] += Eigen::Vector2d(0.01, 0);  // 30 px at f = 3000
  TriangulationOptions options;
  options.max_error_normalized = 1.0 / 3000;
  EXPECT_FALSE(TriangulatePoint(poses, x, options).has_value());
  options.max_error_normalized = 0;
  EXPECT_TRUE(TriangulatePoint(poses, x, options).has_value());
}

TEST(TriangulatePoint, TooFewViewsAndBadInput) {
  EXPECT_FALSE(TriangulatePoint({NadirCamera({0, 0, 100})}, {{0, 0}}, TriangulationOptions{}).has_value());
  EXPECT_THROW(TriangulatePoint({NadirCamera({0, 0, 100})}, {}, TriangulationOptions{}), InputError);
  TriangulationOptions bad;
  bad.min_angle_deg = -1;
  EXPECT_THROW(bad.Check(), InputError);
}

TEST(TriangulationAngleDeg, KnownAngles) {
  EXPECT_NEAR(TriangulationAngleDeg({0, 0, 0}, {2, 0, 0}, {1, 1, 0}), 90.0, 1e-12);
  EXPECT_NEAR(TriangulationAngleDeg({0, 0, 0}, {0, 0, 0}, {1, 1, 0}), 0.0, 1e-12);
  EXPECT_NEAR(TriangulationAngleDeg({-1, 0, 0}, {1, 0, 0}, {0, std::sqrt(3.0), 0}), 60.0, 1e-9);
}

}  // namespace
}  // namespace psfm
