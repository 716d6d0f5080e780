#include "ba/absolute_ba.h"

#include <cmath>

#include <gtest/gtest.h>

#include "core/check.h"
#include "testing/georef_scene.h"

namespace psfm {
namespace {

const testing::GeorefScene& Scene() {
  static const testing::GeorefScene scene = [] {
    testing::GeorefSceneOptions options;
    options.seed = 5;
    return testing::MakeGeorefScene(GenerateSyntheticBlock(testing::GeorefBlockOptions(options)), options);
  }();
  return scene;
}

// The ground truth with perturbed poses and points (no similarity): what the absolute BA sees
// after a good initial alignment.
Reconstruction PerturbedGroundTruth() {
  Reconstruction rec = Scene().model;
  TransformReconstruction(Scene().model_from_world.Inverse(), &rec);
  return rec;
}

double MeanCenterErrorM(const Reconstruction& rec, const Reconstruction& gt) {
  double sum = 0;
  size_t n = 0;
  for (const auto& [id, image] : gt.images) {
    if (!image.registered) continue;
    sum += (ProjectionCenter(rec.images.at(id).cam_from_world) - ProjectionCenter(image.cam_from_world)).norm();
    ++n;
  }
  return sum / n;
}

std::vector<ControlPointConstraint> ControlConstraints(const Reconstruction& rec, const std::vector<int>& indices) {
  const auto& scene = Scene();
  std::map<std::string, image_t> by_name;
  for (const auto& [id, image] : rec.images) by_name[image.name] = id;
  std::vector<ControlPointConstraint> out;
  for (int i : indices) {
    ControlPointConstraint c;
    for (const auto& obs : scene.gcps.points[i].observations) c.observations.push_back({by_name.at(obs.image_name), obs.xy});
    c.prior_xyz = scene.gcp_world[i];
    c.xyz = scene.gcp_world[i] + Eigen::Vector3d(0.05, -0.03, 0.04);
    c.prior_sigma_m = Eigen::Vector3d::Constant(0.02);
    out.push_back(c);
  }
  return out;
}

TEST(AbsoluteBundleAdjust, ControlPointsFixDatumAndRecoverPoses) {
  const double gsd = Scene().block.gsd_m;
  Reconstruction rec = PerturbedGroundTruth();
  const double before = MeanCenterErrorM(rec, Scene().block.ground_truth);
  std::vector<ControlPointConstraint> controls = ControlConstraints(rec, {0, 2, 7});
  const BundleAdjustmentSummary summary = AbsoluteBundleAdjust({}, &controls, {}, &rec);
  ASSERT_TRUE(summary.success) << summary.message;
  const double after = MeanCenterErrorM(rec, Scene().block.ground_truth);
  EXPECT_GT(summary.initial_rmse_px, summary.final_rmse_px);
  EXPECT_LT(summary.final_rmse_px, 0.8);  // image noise 0.5 px
  EXPECT_GT(summary.final_rmse_px, 0.3);
  EXPECT_LT(after, 2.0 * gsd) << "before " << before << " m";
  for (const auto& c : controls) EXPECT_LT((c.xyz - c.prior_xyz).norm(), 0.05);
  // Intrinsics stay fixed.
  EXPECT_EQ(rec.cameras.begin()->second.params, Scene().block.ground_truth.cameras.begin()->second.params);
  RecordProperty("mean_center_error_gsd", std::to_string(after / gsd));
}

// The priors are part of the common adjuster's configuration: another backend gets them too.
TEST(AbsoluteBundleAdjust, SecondBackendGetsThePriors) {
  const double gsd = Scene().block.gsd_m;
  Reconstruction rec = PerturbedGroundTruth();
  std::vector<ControlPointConstraint> controls = ControlConstraints(rec, {0, 2, 7});
  AbsoluteBundleAdjustmentOptions options;
  options.backend = "ceres_iterative";
  const BundleAdjustmentSummary summary = AbsoluteBundleAdjust(options, &controls, {}, &rec);
  ASSERT_TRUE(summary.success) << summary.message;
  EXPECT_EQ(summary.solver, "ITERATIVE_SCHUR");
  EXPECT_LT(summary.final_rmse_px, 0.8);
  EXPECT_LT(MeanCenterErrorM(rec, Scene().block.ground_truth), 2.0 * gsd);
  for (const auto& c : controls) EXPECT_LT((c.xyz - c.prior_xyz).norm(), 0.05);
}

TEST(AbsoluteBundleAdjust, CameraCenterPriorsFixDatum) {
  Reconstruction rec = PerturbedGroundTruth();
  // Shift the whole block by 2 m; exact GPS priors must pull it back.
  TransformReconstruction(Sim3d{1.0, Eigen::Quaterniond::Identity(), Eigen::Vector3d(2.0, -1.0, 0.5)}, &rec);
  std::vector<CameraCenterPrior> priors;
  for (const auto& [id, image] : Scene().block.ground_truth.images) {
    if (image.registered) priors.push_back({id, ProjectionCenter(image.cam_from_world), Eigen::Vector3d::Constant(0.1)});
  }
  std::vector<ControlPointConstraint> none;
  const BundleAdjustmentSummary summary = AbsoluteBundleAdjust({}, &none, priors, &rec);
  ASSERT_TRUE(summary.success) << summary.message;
  EXPECT_LT(MeanCenterErrorM(rec, Scene().block.ground_truth), 0.05);
}

TEST(AbsoluteBundleAdjust, NoDatumFails) {
  Reconstruction rec = PerturbedGroundTruth();
  const Reconstruction before = rec;
  std::vector<ControlPointConstraint> controls = ControlConstraints(rec, {0, 2});
  const BundleAdjustmentSummary summary = AbsoluteBundleAdjust({}, &controls, {}, &rec);
  EXPECT_FALSE(summary.success);
  EXPECT_NE(summary.message.find("no datum"), std::string::npos);
  EXPECT_EQ(rec.images.begin()->second.cam_from_world.translation, before.images.begin()->second.cam_from_world.translation);
}

TEST(AbsoluteBundleAdjustmentOptions, CheckNamesField) {
  AbsoluteBundleAdjustmentOptions options;
  options.loss_scale_px = 0;
  try {
    options.Check();
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("loss_scale_px"), std::string::npos);
  }
}

}  // namespace
}  // namespace psfm
