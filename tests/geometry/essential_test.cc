#include "geometry/essential.h"

#include <Eigen/SVD>
#include <gtest/gtest.h>

#include "testing/geometry_synthetic.h"

namespace psfm {
namespace {

using testing::MakeSyntheticTwoView;
using testing::RotationErrorDeg;

TEST(CrossMatrix, IsCrossProduct) {
  const Eigen::Vector3d a(1, -2, 3), b(0.5, 4, -1);
  EXPECT_LT((CrossMatrix(a) * b - a.cross(b)).norm(), 1e-15);
}

TEST(EssentialFromPose, EpipolarConstraintHolds) {
  const auto s = MakeSyntheticTwoView(1, 20, 0.0, 0.0);
  const Eigen::Matrix3d E = EssentialFromPose(s.cam2_from_cam1);
  for (size_t i = 0; i < s.points.size(); ++i) {
    EXPECT_NEAR(s.bearings2[i].dot(E * s.bearings1[i]), 0.0, 1e-12);
    EXPECT_LT(SquaredSampsonAngularError(E, s.bearings1[i], s.bearings2[i]), 1e-20);
  }
}

TEST(DecomposeEssential, OneCandidateIsTheTruePose) {
  const auto s = MakeSyntheticTwoView(2, 20, 0.0, 0.0);
  const Eigen::Matrix3d E = EssentialFromPose(s.cam2_from_cam1);
  const Eigen::Vector3d t_true = s.cam2_from_cam1.translation.normalized();
  int matches = 0;
  for (const Rigid3d& pose : DecomposeEssential(-3.0 * E)) {  // sign and scale do not matter
    EXPECT_NEAR(pose.translation.norm(), 1.0, 1e-12);
    EXPECT_NEAR(pose.rotation.toRotationMatrix().determinant(), 1.0, 1e-12);
    if (RotationErrorDeg(pose.rotation, s.cam2_from_cam1.rotation) < 1e-8 && (pose.translation - t_true).norm() < 1e-9)
      ++matches;
  }
  EXPECT_EQ(matches, 1);
}

TEST(PoseFromEssential, CheiralityPicksTruePose) {
  const auto s = MakeSyntheticTwoView(3, 30, 0.0, 0.0);
  std::vector<size_t> all(s.points.size());
  for (size_t i = 0; i < all.size(); ++i) all[i] = i;
  size_t in_front = 0;
  const auto pose = PoseFromEssential(EssentialFromPose(s.cam2_from_cam1), s.bearings1, s.bearings2, all, all.size(),
                                      &in_front);
  ASSERT_TRUE(pose.has_value());
  EXPECT_EQ(in_front, all.size());
  EXPECT_LT(RotationErrorDeg(pose->rotation, s.cam2_from_cam1.rotation), 1e-8);
  EXPECT_LT((pose->translation - s.cam2_from_cam1.translation.normalized()).norm(), 1e-9);
}

TEST(MidpointDepths, ExactAndParallel) {
  Rigid3d cam2_from_cam1;
  cam2_from_cam1.translation = Eigen::Vector3d(-1, 0, 0);  // cam2 centre at x = +1 in cam1
  const Eigen::Vector3d X(0.5, 0.2, 4);
  const auto d = MidpointDepths(cam2_from_cam1, X.normalized(), (cam2_from_cam1 * X).normalized());
  ASSERT_TRUE(d.has_value());
  EXPECT_NEAR((*d)(0), X.norm(), 1e-12);
  EXPECT_NEAR((*d)(1), (cam2_from_cam1 * X).norm(), 1e-12);
  EXPECT_FALSE(MidpointDepths(cam2_from_cam1, Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitZ()).has_value());
}

TEST(SquaredSampsonAngularError, GrowsWithAngularOffset) {
  Rigid3d cam2_from_cam1;
  cam2_from_cam1.translation = Eigen::Vector3d(1, 0, 0);
  const Eigen::Matrix3d E = EssentialFromPose(cam2_from_cam1);
  // With t along x, the epipolar plane of b1 = z is the xz plane; b2 is b1 rotated about x,
  // i.e. `angle` out of that plane.
  const Eigen::Vector3d b1 = Eigen::Vector3d::UnitZ();
  const double angle = 1e-3;
  const Eigen::Vector3d b2(0, std::sin(angle), std::cos(angle));
  // Only b2 is off the plane: the Sampson split gives angle^2 / 2 for two equal gradients.
  EXPECT_NEAR(SquaredSampsonAngularError(E, b1, b2), angle * angle / 2, 1e-10);
  EXPECT_NEAR(SquaredSampsonAngularError(E, b1, b1), 0.0, 1e-20);
}

TEST(EightPointEssential, ExactOnNoiseFreeData) {
  const auto s = MakeSyntheticTwoView(2, 20, 0.0, 0.0);
  std::vector<size_t> idx(20);
  for (size_t i = 0; i < idx.size(); ++i) idx[i] = i;
  const auto E = EightPointEssential(s.bearings1, s.bearings2, idx);
  ASSERT_TRUE(E.has_value());
  Eigen::Matrix3d truth = EssentialFromPose(s.cam2_from_cam1);
  truth /= truth.norm();
  EXPECT_LT(std::min((*E - truth).norm(), (*E + truth).norm()), 1e-8);
}

// The QR-reduced solve equals the textbook one (SVD of the whole N x 9 system) on noisy data
// with outliers, for 8 (the padded case), 9 and many correspondences.
TEST(EightPointEssential, EqualsTheFullSystemSvd) {
  const auto s = MakeSyntheticTwoView(5, 600, 0.2, 1.0);
  for (size_t n : {size_t{8}, size_t{9}, size_t{57}, size_t{600}}) {
    std::vector<size_t> idx;
    for (size_t i = 0; i < n; ++i) idx.push_back((i * 7) % 600);
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(std::max<size_t>(n, 9)), 9);
    for (size_t r = 0; r < n; ++r)
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
          A(static_cast<Eigen::Index>(r), 3 * i + j) = s.bearings2[idx[r]][i] * s.bearings1[idx[r]][j];
    const Eigen::JacobiSVD<Eigen::MatrixXd> full(A, Eigen::ComputeFullV);
    Eigen::Matrix3d linear;
    for (int k = 0; k < 9; ++k) linear(k / 3, k % 3) = full.matrixV()(k, 8);
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(linear, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d reference = svd.matrixU() * Eigen::Vector3d(1, 1, 0).asDiagonal() * svd.matrixV().transpose();
    reference /= reference.norm();
    const auto E = EightPointEssential(s.bearings1, s.bearings2, idx);
    ASSERT_TRUE(E.has_value()) << n;
    EXPECT_NEAR(E->norm(), 1.0, 1e-12);
    EXPECT_LT(std::min((*E - reference).norm(), (*E + reference).norm()), 1e-9) << n;
  }
}

}  // namespace
}  // namespace psfm
