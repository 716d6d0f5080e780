#include "mapper/incremental_mapper.h"

#include <gtest/gtest.h>

#include "core/check.h"
#include "core/timer.h"
#include "synth/model_compare.h"
#include "synth/synthetic_block.h"
#include "testing/scene_synthetic.h"

namespace psfm {
namespace {

testing::MapperScene GridScene(double outlier_ratio, uint64_t seed = 1) {
  testing::MapperSceneOptions o;
  o.grid_x = 5;
  o.grid_y = 4;
  o.spacing_m = 35;
  o.num_points = 3000;
  o.outlier_ratio = outlier_ratio;
  o.seed = seed;
  return testing::MakeMapperScene(o);
}

double MeanReprojectionError(Reconstruction rec) { return UpdateReprojectionErrors(&rec); }

// BA of the ground truth with the noisy observations: the optimum the mapper should reach (the
// scene's own noise floor; camera centres of this small block scatter by ~0.07 m about truth).
Reconstruction NoiseFloor(const testing::MapperScene& scene) {
  Reconstruction reference = scene.truth;
  GlobalBundleAdjust({}, &reference);
  return reference;
}

TEST(RunIncrementalMapper, GridSceneWithoutOutliers) {
  const testing::MapperScene scene = GridScene(0);
  const MapperResult result = RunIncrementalMapper(scene.input, {});
  ASSERT_EQ(result.models.size(), 1u);
  const Reconstruction& model = result.models[0];
  EXPECT_EQ(model.images.size(), scene.truth.images.size());
  EXPECT_TRUE(result.unregistered.empty());
  EXPECT_LT(MeanReprojectionError(model), 0.8);
  // 100 m flight, 900 px focal: GSD ~ 0.11 m.
  EXPECT_LT(testing::AlignedCenterRmse(scene.truth, model), 0.1);
  EXPECT_LT(testing::AlignedCenterRmse(NoiseFloor(scene), model), 0.01);
  EXPECT_GT(model.points3D.size(), 1500u);
  EXPECT_GT(MeanTrackLength(model), 3.0);
  EXPECT_GE(result.stats.num_global_ba, 2);
  EXPECT_GE(result.stats.num_local_ba, 17);
}

TEST(RunIncrementalMapper, GridSceneWithOutlierMatches) {
  const testing::MapperScene scene = GridScene(0.15);
  const MapperResult result = RunIncrementalMapper(scene.input, {});
  ASSERT_EQ(result.models.size(), 1u);
  const Reconstruction& model = result.models[0];
  EXPECT_EQ(model.images.size(), scene.truth.images.size());
  EXPECT_LT(MeanReprojectionError(model), 0.8);
  EXPECT_LT(testing::AlignedCenterRmse(scene.truth, model), 0.1);
  EXPECT_LT(testing::AlignedCenterRmse(NoiseFloor(scene), model), 0.01);
  // Observations agree with the true tracks (outlier matches did not enter the model).
  size_t wrong = 0, total = 0;
  for (const auto& [id, point] : model.points3D) {
    std::map<point3D_t, int> votes;
    for (const TrackElement& el : point.track)
      ++votes[scene.truth.images.at(el.image_id).points2D[el.point2D_idx].point3D_id];
    int best = 0;
    for (const auto& kv : votes) best = std::max(best, kv.second);
    wrong += point.track.size() - best;
    total += point.track.size();
  }
  EXPECT_LT(static_cast<double>(wrong) / total, 0.005);
}

TEST(RunIncrementalMapper, DisconnectedInputGivesTwoModels) {
  testing::MapperScene a = GridScene(0, 2);
  const testing::MapperScene b = GridScene(0, 3);
  // Append b with image ids shifted by 100: no matches between the two blocks.
  for (const auto& [id, image] : b.input.images) {
    MapperImage copy = image;
    copy.image_id = id + 100;
    a.input.images[id + 100] = copy;
  }
  for (MapperPair pair : b.input.pairs) {
    pair.image_id1 += 100;
    pair.image_id2 += 100;
    a.input.pairs.push_back(pair);
  }
  a.input.images[500] = MapperImage{500, 1, "lonely.jpg", {Eigen::Vector2d(1, 1)}};
  const MapperResult result = RunIncrementalMapper(a.input, {});
  ASSERT_EQ(result.models.size(), 2u);
  EXPECT_EQ(result.models[0].images.size(), 20u);
  EXPECT_EQ(result.models[1].images.size(), 20u);
  for (const Reconstruction& model : result.models) {
    const bool first_block = model.images.begin()->first < 100;
    for (const auto& [id, image] : model.images) EXPECT_EQ(id < 100, first_block);
  }
  ASSERT_EQ(result.unregistered.size(), 1u);
  EXPECT_EQ(result.unregistered.at(500), "no verified matches with other images");
  IncrementalMapperOptions single;
  single.multiple_models = false;
  EXPECT_EQ(RunIncrementalMapper(a.input, single).models.size(), 1u);
}

TEST(RunIncrementalMapper, TooFewMatchesGivesNoModelAndReasons) {
  testing::MapperSceneOptions o;
  o.grid_x = 3;
  o.grid_y = 1;
  o.num_points = 60;
  o.min_pair_matches = 1;
  const testing::MapperScene scene = testing::MakeMapperScene(o);
  const MapperResult result = RunIncrementalMapper(scene.input, {});
  EXPECT_TRUE(result.models.empty());
  ASSERT_EQ(result.unregistered.size(), 3u);
  for (const auto& [id, reason] : result.unregistered) EXPECT_EQ(reason, "no initial pair could be reconstructed");
}

TEST(RunIncrementalMapper, BadOptionsThrow) {
  IncrementalMapperOptions o;
  o.local_ba_num_images = 0;
  EXPECT_THROW(RunIncrementalMapper(MapperInput{}, o), InputError);
}

void ExpectIdentical(const Reconstruction& a, const Reconstruction& b) {
  ASSERT_EQ(a.images.size(), b.images.size());
  ASSERT_EQ(a.points3D.size(), b.points3D.size());
  for (const auto& [id, image] : a.images) {
    EXPECT_EQ(image.cam_from_world.translation, b.images.at(id).cam_from_world.translation);
    EXPECT_EQ(image.cam_from_world.rotation.coeffs(), b.images.at(id).cam_from_world.rotation.coeffs());
  }
  for (const auto& [id, point] : a.points3D) {
    ASSERT_TRUE(b.points3D.count(id));
    EXPECT_EQ(point.xyz, b.points3D.at(id).xyz);
  }
}

TEST(RunIncrementalMapper, DeterministicForSeedWithOneThread) {
  const testing::MapperScene scene = GridScene(0.15, 4);
  IncrementalMapperOptions o;
  o.seed = 11;
  const MapperResult r1 = RunIncrementalMapper(scene.input, o);
  const MapperResult r2 = RunIncrementalMapper(scene.input, o);
  ASSERT_EQ(r1.models.size(), 1u);
  ASSERT_EQ(r2.models.size(), 1u);
  ExpectIdentical(r1.models[0], r2.models[0]);
}

// The synthetic track-level blocks of the synth layer (0.5 px noise, 15% outlier matches):
// issue 4's done-when thresholds on smaller blocks.
void CheckBlock(const SyntheticBlockOptions& so, int num_threads) {
  const SyntheticBlock block = GenerateSyntheticBlock(so);
  IncrementalMapperOptions o;
  o.num_threads = num_threads;
  Timer timer;
  const MapperResult result = RunIncrementalMapper(block.input, o);
  ASSERT_FALSE(result.models.empty());
  const Reconstruction& model = result.models[0];
  const size_t n = block.input.images.size();
  const ModelComparison c = CompareToGroundTruth(model, block.ground_truth, block.gsd_m);
  ASSERT_TRUE(c.success);
  std::cout << "[block] images " << n << " registered " << c.num_registered << " points " << c.num_points3D
            << " centre RMSE " << c.center_error_rmse_m << " m = " << c.center_error_rmse_gsd << " GSD, mean reproj "
            << c.mean_reprojection_error_px << " px, time " << timer.ElapsedSeconds() << " s\n";
  EXPECT_GE(c.registered_ratio, 0.99);
  EXPECT_LE(c.center_error_rmse_gsd, 0.5);
  EXPECT_LE(c.mean_reprojection_error_px, 0.8);
}

TEST(RunIncrementalMapper, SyntheticNadirBlock) {
  SyntheticBlockOptions so;
  so.num_images = 64;
  so.points_per_image = 600;
  CheckBlock(so, 1);
}

TEST(RunIncrementalMapper, SyntheticObliqueBlock) {
  SyntheticBlockOptions so;
  so.num_images = 100;
  so.rig = RigType::kOblique5;
  so.points_per_image = 500;
  CheckBlock(so, 2);
}

// Two mapper runs on the same 40-image block, each model compared with the ground truth.
struct ScheduleRuns {
  MapperResult a, b;
  ModelComparison ca, cb;
};
ScheduleRuns RunTwoSchedules(const IncrementalMapperOptions& oa, const IncrementalMapperOptions& ob) {
  SyntheticBlockOptions so;
  so.num_images = 40;
  so.points_per_image = 500;
  const SyntheticBlock block = GenerateSyntheticBlock(so);
  ScheduleRuns r;
  r.a = RunIncrementalMapper(block.input, oa);
  r.b = RunIncrementalMapper(block.input, ob);
  PSFM_CHECK(!r.a.models.empty() && !r.b.models.empty());
  r.ca = CompareToGroundTruth(r.a.models[0], block.ground_truth, block.gsd_m);
  r.cb = CompareToGroundTruth(r.b.models[0], block.ground_truth, block.gsd_m);
  return r;
}

// Issue 18: the default BA schedule (intermediate global BAs and local BAs stopped at a relative
// cost change of 1e-4) does far fewer Ceres iterations than the full one (every BA to 1e-6, the
// behaviour before session 10) at equal accuracy. Measured on this block: see the README.
TEST(RunIncrementalMapper, BaScheduleDoesFewerIterationsAtEqualAccuracy) {
  IncrementalMapperOptions full;
  full.intermediate_ba_max_iterations = full.ba.max_iterations;
  full.intermediate_ba_function_tolerance = full.ba.function_tolerance;
  full.local_ba_function_tolerance = full.ba.function_tolerance;
  const ScheduleRuns r = RunTwoSchedules(full, IncrementalMapperOptions());
  const MapperResult &a = r.a, &b = r.b;
  const ModelComparison &ca = r.ca, &cb = r.cb;
  ASSERT_TRUE(ca.success && cb.success);
  const int iters_a = a.stats.num_global_ba_iterations + a.stats.num_local_ba_iterations;
  const int iters_b = b.stats.num_global_ba_iterations + b.stats.num_local_ba_iterations;
  std::cout << "[schedule] full: " << iters_a << " iterations (" << a.stats.num_global_ba_iterations
            << " global), RMSE " << ca.center_error_rmse_gsd << " GSD, " << ca.mean_reprojection_error_px
            << " px; default: " << iters_b << " (" << b.stats.num_global_ba_iterations << "), "
            << cb.center_error_rmse_gsd << " GSD, " << cb.mean_reprojection_error_px << " px\n";
  EXPECT_LE(iters_b, 0.7 * iters_a);
  EXPECT_EQ(cb.num_registered, ca.num_registered);
  EXPECT_LE(cb.center_error_rmse_gsd, 1.03 * ca.center_error_rmse_gsd + 0.005);
  EXPECT_LE(cb.mean_reprojection_error_px, 1.02 * ca.mean_reprojection_error_px);
}

// Session 18: the model's last two global BAs stopped like the intermediate ones (what the
// parallel pipeline's jobs do, the merge's final BA converging the merged model) change nothing
// before them and cost fewer global iterations.
TEST(RunIncrementalMapper, IntermediateEndBAsDoFewerGlobalIterations) {
  IncrementalMapperOptions early;
  early.full_end_ba = false;
  const ScheduleRuns r = RunTwoSchedules(IncrementalMapperOptions(), early);
  const MapperResult &a = r.a, &b = r.b;
  const ModelComparison &ca = r.ca, &cb = r.cb;
  ASSERT_TRUE(ca.success && cb.success);
  std::cout << "[end BAs] full: " << a.stats.num_global_ba_iterations << " global iterations, RMSE "
            << ca.center_error_rmse_gsd << " GSD; intermediate: " << b.stats.num_global_ba_iterations << ", "
            << cb.center_error_rmse_gsd << " GSD\n";
  EXPECT_EQ(b.stats.num_local_ba_iterations, a.stats.num_local_ba_iterations);
  EXPECT_LT(b.stats.num_global_ba_iterations, a.stats.num_global_ba_iterations);
  EXPECT_EQ(cb.num_registered, ca.num_registered);
  EXPECT_LE(cb.center_error_rmse_gsd, 1.1 * ca.center_error_rmse_gsd + 0.005);
}

// Session 20: without local BAs (the parallel pipeline's cluster jobs) the mapper registers the
// same images, the global BAs at 20% growth doing the refinement (more of their iterations), at
// the accuracy of the default schedule.
TEST(RunIncrementalMapper, WithoutLocalBAsRegistersTheSameImages) {
  IncrementalMapperOptions no_local;
  no_local.local_ba = false;
  const ScheduleRuns r = RunTwoSchedules(IncrementalMapperOptions(), no_local);
  ASSERT_TRUE(r.ca.success && r.cb.success);
  std::cout << "[local BAs] on: " << r.a.stats.num_local_ba << " local BAs (" << r.a.stats.num_local_ba_iterations
            << " iterations), " << r.a.stats.num_global_ba_iterations << " global iterations, RMSE "
            << r.ca.center_error_rmse_gsd << " GSD, " << r.ca.mean_reprojection_error_px << " px; off: "
            << r.b.stats.num_global_ba_iterations << " global iterations, " << r.cb.center_error_rmse_gsd << " GSD, "
            << r.cb.mean_reprojection_error_px << " px\n";
  EXPECT_GT(r.a.stats.num_local_ba, 0);
  EXPECT_EQ(r.b.stats.num_local_ba, 0);
  EXPECT_EQ(r.b.stats.num_local_ba_iterations, 0);
  EXPECT_EQ(r.cb.num_registered, r.ca.num_registered);
  EXPECT_LE(r.cb.center_error_rmse_gsd, 1.1 * r.ca.center_error_rmse_gsd + 0.005);
  EXPECT_LE(r.cb.mean_reprojection_error_px, 1.05 * r.ca.mean_reprojection_error_px);
}

}  // namespace
}  // namespace psfm
