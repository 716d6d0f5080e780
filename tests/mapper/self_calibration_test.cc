#include "mapper/self_calibration.h"

#include <cmath>

#include <gtest/gtest.h>

#include "core/check.h"
#include "mapper/incremental_mapper.h"
#include "testing/scene_synthetic.h"

namespace psfm {
namespace {

Camera Prior() { return Camera::Pinhole(1, 1000, 800, 900, 900, 499.5, 399.5); }

TEST(CheckIntrinsicsBounds, HandMadeCases) {
  SelfCalibrationOptions o;  // focal ratio 1.5, |k| <= 0.5, principal point within 5% of 1000 px
  const Camera prior = Prior();
  EXPECT_EQ(CheckIntrinsicsBounds(prior, prior, o), "");
  Camera c = prior;
  c.params[kFx] = c.params[kFy] = 900 * 1.49;
  EXPECT_EQ(CheckIntrinsicsBounds(c, prior, o), "");
  c.params[kFx] = c.params[kFy] = 900 * 1.51;
  EXPECT_NE(CheckIntrinsicsBounds(c, prior, o).find("focal"), std::string::npos);
  c.params[kFx] = c.params[kFy] = 900 / 1.51;
  EXPECT_NE(CheckIntrinsicsBounds(c, prior, o).find("focal"), std::string::npos);
  c = prior;
  c.params[kK1] = -0.51;
  EXPECT_NE(CheckIntrinsicsBounds(c, prior, o).find("k1"), std::string::npos);
  c.params[kK1] = -0.06;
  c.params[kK2] = 0.02;
  EXPECT_EQ(CheckIntrinsicsBounds(c, prior, o), "");
  // Corner radius^2 of this camera: t = (499.5^2 + 399.5^2) / 900^2 = 0.505, checked to
  // 1.21 t = 0.611; k1 = k2 = -0.3: slope 1 + 3 k1 t + 5 k2 t^2 = 1 - 0.55 - 0.56 < 0: it folds.
  c.params[kK1] = -0.3;
  c.params[kK2] = -0.3;
  EXPECT_NE(CheckIntrinsicsBounds(c, prior, o).find("folds"), std::string::npos);
  c = prior;
  c.params[kCx] += 49;  // 49 px < 50 px = 5% of 1000
  EXPECT_EQ(CheckIntrinsicsBounds(c, prior, o), "");
  c.params[kCx] += 2;
  EXPECT_NE(CheckIntrinsicsBounds(c, prior, o).find("principal"), std::string::npos);
  c = prior;
  c.params[kK2] = std::nan("");
  EXPECT_NE(CheckIntrinsicsBounds(c, prior, o), "");
}

TEST(SelfCalibrationOptions, CheckNamesField) {
  SelfCalibrationOptions o;
  o.max_focal_ratio = 1;
  EXPECT_THROW(
      {
        try {
          o.Check();
        } catch (const InputError& e) {
          EXPECT_NE(std::string(e.what()).find("max_focal_ratio"), std::string::npos);
          throw;
        }
      },
      InputError);
}

// A 5 x 4 nadir grid over 10 m relief, true camera f = 900 px, k1 = -0.05, k2 = 0.01; the
// mapper is given a prior 10% off in focal and without distortion.
struct Scene {
  testing::MapperScene scene;
  MapperInput biased;
};

Scene MakeScene() {
  testing::MapperSceneOptions o;
  o.grid_x = 5;
  o.grid_y = 4;
  o.spacing_m = 30;
  o.num_points = 3000;
  o.relief_m = 30;
  o.noise_px = 0.3;
  Scene s{testing::MakeMapperScene(o), {}};
  s.biased = s.scene.input;
  Camera& prior = s.biased.cameras.at(1);
  prior = Camera::Pinhole(1, prior.width, prior.height, 1.1 * prior.fx(), 1.1 * prior.fy(), prior.cx(), prior.cy());
  return s;
}

TEST(SelfCalibration, MapperRecoversFocalAndDistortionFromAWrongPrior) {
  const Scene s = MakeScene();
  const Camera& truth = s.scene.truth.cameras.at(1);
  IncrementalMapperOptions fixed;
  const MapperResult a = RunIncrementalMapper(s.biased, fixed);
  ASSERT_EQ(a.models.size(), 1u);
  const double fixed_rmse = testing::AlignedCenterRmse(s.scene.truth, a.models[0]);

  IncrementalMapperOptions calibrating;
  calibrating.self_calibration.enabled = true;
  const MapperResult b = RunIncrementalMapper(s.biased, calibrating);
  ASSERT_EQ(b.models.size(), 1u);
  EXPECT_EQ(b.models[0].images.size(), s.scene.truth.images.size());
  const Camera& c = b.models[0].cameras.at(1);
  const double calibrated_rmse = testing::AlignedCenterRmse(s.scene.truth, b.models[0]);
  std::printf("fixed: centre RMSE %.3f m; self-calibrated: %.3f m, f %.2f (true %.2f), k1 %.4f k2 %.4f\n", fixed_rmse,
              calibrated_rmse, c.fx(), truth.fx(), c.params[kK1], c.params[kK2]);
  EXPECT_NEAR(c.fx() / truth.fx(), 1.0, 0.005);
  EXPECT_DOUBLE_EQ(c.fy(), c.fx());  // one focal length, the prior's aspect ratio
  EXPECT_NEAR(c.params[kK1], truth.params[kK1], 0.01);
  EXPECT_EQ(c.cx(), s.biased.cameras.at(1).cx());  // principal point not refined by default
  // Measured: fixed 1.01 m, self-calibrated 0.024 m (f 899.1 px, k1 -0.0494, k2 0.0104).
  EXPECT_LT(calibrated_rmse, 0.075);
  EXPECT_LT(calibrated_rmse, 0.3 * fixed_rmse);
  Reconstruction model = b.models[0];
  EXPECT_LT(UpdateReprojectionErrors(&model), 0.6);
}

TEST(SelfCalibration, CameraLeavingItsBoundsIsResetToThePriorAndFixed) {
  const Scene s = MakeScene();
  IncrementalMapperOptions o;
  o.self_calibration.enabled = true;
  o.self_calibration.max_focal_ratio = 1.01;  // the true focal is 1 / 1.1 of the prior
  const MapperResult r = RunIncrementalMapper(s.biased, o);
  ASSERT_FALSE(r.models.empty());
  EXPECT_EQ(r.models[0].cameras.at(1).params, s.biased.cameras.at(1).params);
}

TEST(SelfCalibratingBundleAdjust, FixedCamerasAndSmallModelsStayFixed) {
  const Scene s = MakeScene();
  Reconstruction rec = s.scene.truth;
  rec.cameras.at(1) = s.biased.cameras.at(1);
  SelfCalibrationOptions o;
  o.enabled = true;
  std::set<camera_t> frozen;
  o.fixed_camera_ids = {1};
  SelfCalibratingBundleAdjust({}, o, s.biased.cameras, &frozen, &rec);
  EXPECT_EQ(rec.cameras.at(1).params, s.biased.cameras.at(1).params);
  o.fixed_camera_ids.clear();
  o.min_num_images = 21;  // the scene has 20 images
  SelfCalibratingBundleAdjust({}, o, s.biased.cameras, &frozen, &rec);
  EXPECT_EQ(rec.cameras.at(1).params, s.biased.cameras.at(1).params);
  o.min_num_images = 8;
  std::set<camera_t> changed;
  SelfCalibratingBundleAdjust({}, o, s.biased.cameras, &frozen, &rec, &changed);
  EXPECT_EQ(changed, std::set<camera_t>{1});
  EXPECT_TRUE(frozen.empty());
  EXPECT_NEAR(rec.cameras.at(1).fx() / s.scene.truth.cameras.at(1).fx(), 1.0, 0.005);
  const auto described = DescribeCalibration(rec, s.biased.cameras, frozen);
  EXPECT_TRUE(described.at(1).refined);
  EXPECT_FALSE(described.at(1).frozen);
  EXPECT_GT(described.at(1).num_observations, 1000u);
}

}  // namespace
}  // namespace psfm
