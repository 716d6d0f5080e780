#include "geometry/pose_refinement.h"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

namespace psfm {
namespace {

// r = x - target on a 3-vector: the minimum is exact.
struct Offset {
  explicit Offset(double v) : v(v) {}
  template <typename T>
  bool operator()(const T* x, T* r) const {
    r[0] = x[0] - T(v);
    r[1] = x[1] - T(2 * v);
    r[2] = x[2] + T(v);
    return true;
  }
  double v;
};

TEST(SolveSmallPoseProblem, SolvesALinearLeastSquaresProblemExactly) {
  double x[3] = {10, -4, 7};
  ceres::Problem problem;
  problem.AddResidualBlock(new ceres::AutoDiffCostFunction<Offset, 3, 3>(new Offset(0.5)), nullptr, x);
  ASSERT_TRUE(SolveSmallPoseProblem(&problem));
  EXPECT_NEAR(x[0], 0.5, 1e-12);
  EXPECT_NEAR(x[1], 1.0, 1e-12);
  EXPECT_NEAR(x[2], -0.5, 1e-12);
}

TEST(RefinedOrInitial, NormalizesAndFallsBackOnNonFiniteValues) {
  Rigid3d initial;
  initial.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()));
  initial.translation = Eigen::Vector3d(1, 2, 3);
  const Eigen::Quaterniond q(2, 0, 0, 0);  // identity, scaled by 2
  const Rigid3d absolute = RefinedOrInitial(q, Eigen::Vector3d(3, 0, 4), false, initial);
  EXPECT_DOUBLE_EQ(absolute.rotation.w(), 1.0);
  EXPECT_EQ(absolute.translation, Eigen::Vector3d(3, 0, 4));
  const Rigid3d relative = RefinedOrInitial(q, Eigen::Vector3d(3, 0, 4), true, initial);
  EXPECT_DOUBLE_EQ(relative.translation.x(), 0.6);
  EXPECT_DOUBLE_EQ(relative.translation.z(), 0.8);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const Rigid3d bad_t = RefinedOrInitial(q, Eigen::Vector3d(nan, 0, 0), false, initial);
  EXPECT_EQ(bad_t.translation, initial.translation);
  EXPECT_EQ(bad_t.rotation.coeffs(), initial.rotation.coeffs());
  const Rigid3d bad_q = RefinedOrInitial(Eigen::Quaterniond(nan, 0, 0, 0), Eigen::Vector3d(1, 0, 0), true, initial);
  EXPECT_EQ(bad_q.translation, initial.translation);
}

}  // namespace
}  // namespace psfm
