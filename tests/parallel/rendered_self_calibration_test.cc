// Issue 13's self-calibration test on real pixels: psfm's rendered survey (synth/survey.h) whose
// true camera has Brown distortion (k1 = -0.06, k2 = 0.02, the principal point off centre) and
// whose EXIF focal length is 10% too long, reconstructed from its images with no camera file:
// extraction, retrieval + GPS pairs, matching, WCDS + clusters (forced small), self-calibration
// on the global model, the clusters with those intrinsics fixed, merging and the final BA.
// Measured (2 threads, 43 s): 49/49, 4 clusters all merged, f 700.27 (true 700, prior 770),
// k1 -0.0596 (-0.06), k2 0.0202 (0.02), centre RMSE 0.14 GSD, 0.161 px.
#include <cstdio>
#include <filesystem>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "parallel/pipeline.h"
#include "synth/model_compare.h"
#include "synth/survey.h"
#include "testing/render_fixtures.h"

namespace psfm {
namespace {

namespace fs = std::filesystem;

TEST(RenderedSurveySelfCalibration, RecoversFocalAndCentresFromAPrior10PercentOff) {
  SurveyOptions s;
  s.num_images = 48;
  // Half the side of psfm synth's default images (1600x1200, f 1400), the same field of view,
  // so extraction and matching stay quick (about 45 s in all on 2 threads).
  s.flight.image_width = 800;
  s.flight.image_height = 600;
  s.flight.focal_px = 700;
  s.exif_focal_scale = 1.1;
  s.num_threads = 2;
  s.seed = 4;
  const std::string dir = testing::MakeTempDir("rendered_selfcal");
  const SurveyReport written = WriteSurvey(s, dir + "/survey", /*overwrite=*/false, nullptr);
  ASSERT_TRUE(written.success);
  Survey truth;
  PlanSurvey(s, &truth, nullptr);
  const Camera& true_camera = truth.camera;
  ASSERT_NE(true_camera.params[kK1], 0.0);

  PipelineOptions o;
  o.image_dir = dir + "/survey/images";
  o.output_dir = dir + "/out";
  o.clustering.cluster_size = 16;  // forces several clusters that must merge
  o.extraction.sift.max_num_features = 4000;
  o.gps_pair.num_neighbors = 10;
  o.num_threads = 2;
  o.seed = 3;
  o.mapper.self_calibration.enabled = true;  // no camera file: what `reconstruct` does by default
  Reconstruction model;
  const PipelineReport r = RunReconstructionPipeline(o, &model);
  ASSERT_TRUE(r.success) << r.message;
  const ModelComparison c = CompareToGroundTruth(model, truth.ground_truth, truth.gsd_m);
  ASSERT_TRUE(c.success);
  ASSERT_EQ(model.cameras.size(), 1u);
  const Camera& found = model.cameras.begin()->second;
  std::printf("rendered self-calibration: %zu/%zu registered, %zu clusters, centre RMSE %.3f GSD, %.3f px, "
              "f %.2f (true %.2f, prior %.2f), k1 %.4f (%.4f) k2 %.4f (%.4f), %.1f s\n",
              c.num_registered, c.num_ground_truth_images, r.cluster_sizes.size(), c.center_error_rmse_gsd,
              c.mean_reprojection_error_px, found.fx(), true_camera.fx(), 1.1 * true_camera.fx(), found.params[kK1],
              true_camera.params[kK1], found.params[kK2], true_camera.params[kK2], r.metrics.time_s);
  EXPECT_GE(r.cluster_sizes.size(), 2u);
  EXPECT_TRUE(r.merge.unmerged.empty());
  EXPECT_EQ(c.num_registered, c.num_ground_truth_images);
  EXPECT_NEAR(found.fx() / true_camera.fx(), 1.0, 0.005);
  EXPECT_LT(c.center_error_rmse_gsd, 0.5);
  EXPECT_LT(c.mean_reprojection_error_px, 0.6);
  const nlohmann::json intrinsics = r.ToJson().at("intrinsics");
  EXPECT_EQ(intrinsics.at("mode"), "self-calibrated");
  EXPECT_NEAR(intrinsics.at("cameras")[0].at("focal_change_percent").get<double>(), -100.0 / 11, 0.6);
  std::error_code ec;
  fs::remove_all(dir, ec);
}

}  // namespace
}  // namespace psfm
