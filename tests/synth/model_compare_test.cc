#include "synth/model_compare.h"

#include <cmath>

#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/check.h"
#include "synth/synthetic_block.h"

namespace psfm {
namespace {

const SyntheticBlock& Block() {
  static const SyntheticBlock block = [] {
    SyntheticBlockOptions o;
    o.num_images = 30;
    o.points_per_image = 200;
    o.seed = 21;
    return GenerateSyntheticBlock(o);
  }();
  return block;
}

TEST(CompareToGroundTruth, GroundTruthAgainstItselfIsPerfect) {
  const SyntheticBlock& b = Block();
  const ModelComparison c = CompareToGroundTruth(b.ground_truth, b.ground_truth, b.gsd_m);
  ASSERT_TRUE(c.success);
  EXPECT_EQ(c.num_registered, b.ground_truth.images.size());
  EXPECT_EQ(c.num_alignment_inliers, c.num_registered);
  EXPECT_DOUBLE_EQ(c.registered_ratio, 1.0);
  EXPECT_LT(c.center_error_rmse_m, 1e-9);
  EXPECT_LT(c.rotation_error_max_deg, 1e-6);
  EXPECT_NEAR(c.gt_from_estimate.scale, 1, 1e-12);
  // Mean reprojection error of a 2D Gaussian with sigma 0.5: sigma sqrt(pi/2).
  EXPECT_NEAR(c.mean_reprojection_error_px, 0.5 * std::sqrt(M_PI / 2), 0.03);
}

TEST(CompareToGroundTruth, SimilarityTransformedCopyIsPerfect) {
  const SyntheticBlock& b = Block();
  Reconstruction est = b.ground_truth;
  Sim3d s;
  s.scale = 0.0123;
  s.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(1.1, Eigen::Vector3d(0.3, -0.5, 0.8).normalized()));
  s.translation = Eigen::Vector3d(5, -7, 2);
  TransformReconstruction(s, &est);
  const ModelComparison c = CompareToGroundTruth(est, b.ground_truth, b.gsd_m);
  ASSERT_TRUE(c.success);
  EXPECT_EQ(c.num_alignment_inliers, c.num_registered);
  EXPECT_LT(c.center_error_max_m, 1e-6);
  EXPECT_LT(c.rotation_error_max_deg, 1e-6);
  EXPECT_NEAR(c.gt_from_estimate.scale, 1 / s.scale, 1e-6);
  EXPECT_NEAR(c.mean_reprojection_error_px, 0.5 * std::sqrt(M_PI / 2), 0.03);  // invariant
}

TEST(CompareToGroundTruth, PerturbedCopyGivesExactKnownErrors) {
  const SyntheticBlock& b = Block();
  Reconstruction est = b.ground_truth;
  // Unregister two images, move one camera by 10 m (an alignment outlier), rotate another by 3°.
  auto it = est.images.begin();
  it->second.registered = false;
  (++it)->second.registered = false;
  Image& moved = (++it)->second;
  const Eigen::Vector3d center = ProjectionCenter(moved.cam_from_world) + Eigen::Vector3d(6, 0, 8);
  moved.cam_from_world.translation = -(moved.cam_from_world.rotation * center);
  Image& turned = (++it)->second;
  const Eigen::Vector3d c0 = ProjectionCenter(turned.cam_from_world);
  turned.cam_from_world.rotation =
      Eigen::Quaterniond(Eigen::AngleAxisd(3.0 * M_PI / 180, Eigen::Vector3d::UnitX())) * turned.cam_from_world.rotation;
  turned.cam_from_world.translation = -(turned.cam_from_world.rotation * c0);
  const ModelComparison c = CompareToGroundTruth(est, b.ground_truth, b.gsd_m);
  ASSERT_TRUE(c.success);
  const size_t n = b.ground_truth.images.size() - 2;
  EXPECT_EQ(c.num_registered, n);
  EXPECT_NEAR(c.registered_ratio, static_cast<double>(n) / b.ground_truth.images.size(), 1e-12);
  EXPECT_EQ(c.num_alignment_inliers, n - 1);
  EXPECT_LT(c.center_error_median_m, 1e-9);
  EXPECT_NEAR(c.center_error_max_m, 10, 1e-9);
  EXPECT_NEAR(c.center_error_rmse_m, std::sqrt(100.0 / n), 1e-9);
  EXPECT_NEAR(c.center_error_rmse_gsd, std::sqrt(100.0 / n) / b.gsd_m, 1e-6);
  EXPECT_LT(c.rotation_error_median_deg, 1e-9);
  EXPECT_NEAR(c.rotation_error_max_deg, 3, 1e-9);
}

TEST(CompareToGroundTruth, TooFewImagesFailsCleanly) {
  const SyntheticBlock& b = Block();
  Reconstruction est = b.ground_truth;
  int keep = 2;
  for (auto& kv : est.images) kv.second.registered = keep-- > 0;
  const ModelComparison c = CompareToGroundTruth(est, b.ground_truth, b.gsd_m);
  EXPECT_FALSE(c.success);
  EXPECT_EQ(c.num_registered, 2u);
  EXPECT_THROW(CompareToGroundTruth(est, b.ground_truth, 0.0), InputError);
}

TEST(ModelComparisonToJson, HasFields) {
  const SyntheticBlock& b = Block();
  const ModelComparison c = CompareToGroundTruth(b.ground_truth, b.ground_truth, b.gsd_m);
  const nlohmann::json j = nlohmann::json::parse(ModelComparisonToJson(c));
  EXPECT_EQ(j.at("success").get<bool>(), true);
  EXPECT_EQ(j.at("num_registered").get<size_t>(), c.num_registered);
  EXPECT_DOUBLE_EQ(j.at("gsd_m").get<double>(), b.gsd_m);
  EXPECT_TRUE(j.at("gt_from_estimate").contains("scale"));
}

}  // namespace
}  // namespace psfm
