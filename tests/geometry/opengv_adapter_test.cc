#include "geometry/opengv_adapter.h"

#include <gtest/gtest.h>

#include "geometry/essential.h"
#include "testing/geometry_synthetic.h"

namespace psfm {
namespace {

using testing::MakeSyntheticAbsolute;
using testing::MakeSyntheticTwoView;
using testing::RotationErrorDeg;

// Our convention b2^T E b1 = 0 (OpenGV's is the transpose): one of the solutions is the truth.
TEST(FivePointEssentials, ContainsTrueEssentialInOurConvention) {
  const auto s = MakeSyntheticTwoView(1, 5, 0.0, 0.0);
  const std::vector<size_t> idx = {0, 1, 2, 3, 4};
  const auto essentials = FivePointEssentials(s.bearings1, s.bearings2, idx);
  ASSERT_FALSE(essentials.empty());
  EXPECT_LE(essentials.size(), 10u);
  Eigen::Matrix3d truth = EssentialFromPose(s.cam2_from_cam1);
  truth /= truth.norm();
  double best = 1e9;
  for (const auto& E : essentials) {
    EXPECT_NEAR(E.norm(), 1.0, 1e-12);
    for (size_t i : idx) EXPECT_NEAR(s.bearings2[i].dot(E * s.bearings1[i]), 0.0, 1e-9);
    best = std::min({best, (E - truth).norm(), (E + truth).norm()});
  }
  EXPECT_LT(best, 1e-8);
}

// OpenGV returns [R_world_from_cam | C]; the adapter must return cam_from_world.
TEST(P3PKneip, ReturnsCamFromWorld) {
  const auto s = MakeSyntheticAbsolute(3, 3, 0.0, 0.0);
  const auto poses = P3PKneip(s.bearings, s.points_world, {0, 1, 2});
  ASSERT_FALSE(poses.empty());
  EXPECT_LE(poses.size(), 4u);
  double best = 1e9;
  for (const Rigid3d& pose : poses)
    best = std::min(best, RotationErrorDeg(pose.rotation, s.cam_from_world.rotation) +
                              (pose.translation - s.cam_from_world.translation).norm());
  EXPECT_LT(best, 1e-6);
}

TEST(EPnP, ExactOnNoiseFreeData) {
  const auto s = MakeSyntheticAbsolute(4, 12, 0.0, 0.0);
  std::vector<size_t> idx(12);
  for (size_t i = 0; i < idx.size(); ++i) idx[i] = i;
  const auto pose = EPnP(s.bearings, s.points_world, idx);
  ASSERT_TRUE(pose.has_value());
  EXPECT_LT(RotationErrorDeg(pose->rotation, s.cam_from_world.rotation), 1e-6);
  EXPECT_LT((ProjectionCenter(*pose) - ProjectionCenter(s.cam_from_world)).norm(), 1e-6);
}

}  // namespace
}  // namespace psfm
