// End to end from a database (extract / match skipped): a ~150-image nadir block with clusters
// of at most 40 images, against ground truth and against --mode incremental; thread-count
// independence and resume.
#include "parallel/pipeline.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "features/database.h"
#include "synth/model_compare.h"
#include "testing/parallel_scene.h"
#include "testing/parallel_workspace.h"

namespace psfm {
namespace {

namespace fs = std::filesystem;

// Measured centre RMSE of the parallel model: 0.50 GSD; asserted within 3x.
constexpr double kMaxCenterRmseGsd = 1.5;

class PipelineTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    SyntheticBlockOptions options;
    options.num_images = 150;
    options.points_per_image = 400;
    options.seed = 21;
    workspace_ = new testing::ParallelWorkspace(testing::MakeParallelWorkspace(options, "pipeline"));
    parallel_ = new PipelineReport(RunReconstructionPipeline(Options("par2", 2), &parallel_model_));
  }
  static void TearDownTestSuite() {
    testing::RemoveParallelWorkspace(*workspace_);
    delete workspace_;
    delete parallel_;
  }
  static PipelineOptions Options(const std::string& out, int threads) {
    PipelineOptions o;
    o.database_path = workspace_->database_path;
    o.output_dir = workspace_->dir + "/" + out;
    o.clustering.cluster_size = 40;
    o.num_threads = threads;
    o.seed = 7;
    return o;
  }
  static ModelComparison Compare(const Reconstruction& model) {
    return CompareToGroundTruth(model, workspace_->block.ground_truth, workspace_->block.gsd_m);
  }
  static testing::ParallelWorkspace* workspace_;
  static PipelineReport* parallel_;
  static Reconstruction parallel_model_;
};
testing::ParallelWorkspace* PipelineTest::workspace_ = nullptr;
PipelineReport* PipelineTest::parallel_ = nullptr;
Reconstruction PipelineTest::parallel_model_;

TEST_F(PipelineTest, ParallelRegistersAllAndMatchesIncrementalAccuracy) {
  const PipelineReport& r = *parallel_;
  ASSERT_TRUE(r.success) << r.message;
  EXPECT_GE(r.cluster_sizes.size(), 4u);
  for (size_t size : r.cluster_sizes) EXPECT_LE(size, 40u);
  EXPECT_GT(r.wcds_size, 0u);
  EXPECT_LT(r.wcds_ratio, 0.8);
  EXPECT_GE(r.merge.merges.size(), r.cluster_sizes.size() - 1);
  const ModelComparison par = Compare(parallel_model_);
  ASSERT_TRUE(par.success);
  EXPECT_GE(par.registered_ratio, 0.99) << r.missing.size() << " missing";
  EXPECT_LT(par.center_error_rmse_gsd, kMaxCenterRmseGsd);
  std::printf("parallel: %zu/%zu registered, centre RMSE %.4f m (%.2f GSD), %.3f px, %.1f s\n", par.num_registered,
              par.num_ground_truth_images, par.center_error_rmse_m, par.center_error_rmse_gsd,
              par.mean_reprojection_error_px, r.metrics.time_s);

  PipelineOptions inc_options = Options("inc", 2);
  inc_options.mode = ReconstructMode::kIncremental;
  Reconstruction inc_model;
  const PipelineReport inc = RunReconstructionPipeline(inc_options, &inc_model);
  ASSERT_TRUE(inc.success) << inc.message;
  const ModelComparison ic = Compare(inc_model);
  ASSERT_TRUE(ic.success);
  std::printf("incremental: %zu/%zu registered, centre RMSE %.4f m (%.2f GSD), %.3f px, %.1f s\n", ic.num_registered,
              ic.num_ground_truth_images, ic.center_error_rmse_m, ic.center_error_rmse_gsd,
              ic.mean_reprojection_error_px, inc.metrics.time_s);
  // With cross-cluster track completion measured 0.0327 m against 0.0325 m (1.006x; without it
  // 0.50 against 0.46 GSD).
  EXPECT_LE(par.center_error_rmse_m, 1.05 * ic.center_error_rmse_m + 0.05 * workspace_->block.gsd_m);
  EXPECT_GT(r.merge.track_completion.num_merged, 0u);
  EXPECT_GT(r.merge.track_completion.num_pairs, 0u);
  // Merge queries read only their own pairs: the largest one reads far fewer rows than the
  // database has verified pairs (the whole-table scan before), and none twice (cache).
  const size_t num_pairs = Database(workspace_->database_path, DatabaseMode::kReadOnly).NumVerifiedPairs();
  EXPECT_LT(r.merge.max_query_rows_read, num_pairs / 4);
  EXPECT_LE(r.merge.io.rows_read, num_pairs);

  // The run's peak is the largest stage peak, also in report.json.
  size_t largest_stage = 0;
  for (const StageRecord& s : r.stages) largest_stage = std::max(largest_stage, s.peak_memory_bytes);
  EXPECT_GT(largest_stage, 0u);
  EXPECT_EQ(r.PeakMemoryBytes(), largest_stage);
  EXPECT_EQ(r.ToJson().at("peak_memory_bytes").get<size_t>(), largest_stage);

  for (const char* file : {"sparse/cameras.bin", "sparse/images.txt", "model.ply", "match_graph.json", "wcds.json",
                           "clusters.json", "report.json", "jobs/wcds/job.json", "jobs/cluster_000/job.json"})
    EXPECT_TRUE(fs::exists(fs::path(Options("par2", 2).output_dir) / file)) << file;
}

TEST_F(PipelineTest, OneAndTwoThreadsGiveTheSameModel) {
  Reconstruction one;
  const PipelineReport r = RunReconstructionPipeline(Options("par1", 1), &one);
  ASSERT_TRUE(r.success);
  EXPECT_EQ(NumRegisteredImages(one), NumRegisteredImages(parallel_model_));
  EXPECT_EQ(one.points3D.size(), parallel_model_.points3D.size());
  const double distance = testing::MaxCenterDistance(one, parallel_model_);
  std::printf("1 vs 2 threads: camera centres within %.3g m (%.3g GSD)\n", distance, distance / workspace_->block.gsd_m);
  // Round-off: Ceres sums the cost and gradient of 2 threads in dynamically scheduled chunks, so
  // the 2-thread run itself varies from run to run. Measured 3.4e-14 to 1.4e-13 m until session 17;
  // since session 18 (window 3, intermediate end BAs in the jobs) 3.0e-14 to 3.3e-12 m over 7 runs
  // (the LM steps carry the round-off further); asserted within 3x. 1e-11 m is 1.4e-10 GSD.
  EXPECT_LT(distance, 1e-11);
}

// The BA seam: a second backend, selected by BundleAdjustmentOptions::backend (here for the
// mapper's and the merge's BAs), runs the whole pipeline to the same accuracy.
TEST_F(PipelineTest, SecondBaBackendRunsThePipeline) {
  PipelineOptions o = Options("iterative", 2);
  o.mapper.ba.backend = "ceres_iterative";
  o.merge.ba.backend = "ceres_iterative";
  Reconstruction model;
  const PipelineReport r = RunReconstructionPipeline(o, &model);
  ASSERT_TRUE(r.success) << r.message;
  EXPECT_EQ(r.merge.final_ba.solver, "ITERATIVE_SCHUR");
  const ModelComparison c = Compare(model);
  ASSERT_TRUE(c.success);
  std::printf("ceres_iterative backend: %zu/%zu registered, centre RMSE %.4f m (%.2f GSD), %.3f px, %.1f s\n",
              c.num_registered, c.num_ground_truth_images, c.center_error_rmse_m, c.center_error_rmse_gsd,
              c.mean_reprojection_error_px, r.metrics.time_s);
  EXPECT_GE(c.registered_ratio, 0.99);
  EXPECT_LT(c.center_error_rmse_gsd, kMaxCenterRmseGsd);
}

TEST_F(PipelineTest, ResumeReusesFinishedJobs) {
  Reconstruction again;
  const PipelineReport r = RunReconstructionPipeline(Options("par2", 2), &again);
  ASSERT_TRUE(r.success);
  EXPECT_EQ(r.num_jobs_reused, r.jobs.size());
  EXPECT_EQ(NumRegisteredImages(again), NumRegisteredImages(parallel_model_));
  EXPECT_LT(testing::MaxCenterDistance(again, parallel_model_), 1e-6 * workspace_->block.gsd_m * 1000);
}


// Issue 13's acceptance test at track level: the block's true cameras have Brown distortion
// (k1 = -0.05, k2 = 0.02, small p1, p2, principal point a few px off centre), the database
// holds a prior 10% off in focal with no distortion (what EXIF gives), and no camera file:
// the pipeline self-calibrates on the WCDS model, runs the clusters with those intrinsics
// fixed and refines again in the final BA, with default options (no refine_principal_point).
// Measured (2 threads): 80/80, focal 0.086% off, centre RMSE 0.397 GSD, 0.315 px.
TEST(PipelineSelfCalibration, RecoversFocalAndAccuracyFromAWrongPrior) {
  SyntheticBlockOptions options;
  options.num_images = 80;
  options.points_per_image = 400;
  options.noise_px = 0.3;
  options.seed = 5;
  testing::ParallelWorkspace ws = testing::MakeParallelWorkspace(options, "selfcal");
  {
    Database db(ws.database_path, /*must_exist=*/true);
    for (Camera c : db.ReadAllCameras()) {
      c = Camera::Pinhole(c.camera_id, c.width, c.height, 1.1 * c.fx(), 1.1 * c.fy(), 0.5 * (c.width - 1),
                          0.5 * (c.height - 1));
      db.UpdateCamera(c);
    }
  }
  auto run = [&](const std::string& out, bool calibrate, Reconstruction* model, double job_growth = 0) {
    PipelineOptions o;
    o.job_global_ba_growth = job_growth;
    o.database_path = ws.database_path;
    o.output_dir = ws.dir + "/" + out;
    o.clustering.cluster_size = 25;
    o.num_threads = 2;
    o.seed = 3;
    o.mapper.self_calibration.enabled = calibrate;
    // Default options: the block's principal point is (4, -2) px off the prior's image centre;
    // with it never refined the centres came out 2.70 GSD RMSE from the truth, with the prior at
    // the true principal point (fixed) 0.43 GSD. The automatic principal-point trial keeps it
    // from 8 images on (RMSE gains 10-15%): 0.397 GSD, as with --refine-principal-point.
    return RunReconstructionPipeline(o, model);
  };
  Reconstruction model;
  const PipelineReport r = run("calibrated", true, &model);
  ASSERT_TRUE(r.success) << r.message;
  EXPECT_GE(r.cluster_sizes.size(), 3u);
  EXPECT_TRUE(r.merge.unmerged.empty());
  const ModelComparison c = CompareToGroundTruth(model, ws.block.ground_truth, ws.block.gsd_m);
  ASSERT_TRUE(c.success);
  const Camera& truth = ws.block.ground_truth.cameras.at(1);
  const Camera& found = model.cameras.at(1);
  std::printf("self-calibrated: %zu/%zu registered, centre RMSE %.3f GSD, %.3f px, f %.2f (true %.2f, prior %.2f), "
              "k1 %.4f (%.4f) k2 %.4f (%.4f), %.1f s\n",
              c.num_registered, c.num_ground_truth_images, c.center_error_rmse_gsd, c.mean_reprojection_error_px,
              found.fx(), truth.fx(), 1.1 * truth.fx(), found.params[kK1], truth.params[kK1], found.params[kK2],
              truth.params[kK2], r.metrics.time_s);
  EXPECT_GE(c.registered_ratio, 0.99);
  EXPECT_NEAR(found.fx() / truth.fx(), 1.0, 0.005);
  EXPECT_LT(c.center_error_rmse_gsd, 0.5);
  EXPECT_LT(c.mean_reprojection_error_px, 0.6);
  // The clusters ran with the WCDS model's intrinsics, fixed.
  for (const JobResult& job : r.jobs) EXPECT_TRUE(job.success) << job.name;
  const nlohmann::json intrinsics = r.ToJson().at("intrinsics");
  EXPECT_EQ(intrinsics.at("mode"), "self-calibrated");
  ASSERT_EQ(intrinsics.at("cameras").size(), 1u);
  EXPECT_NEAR(intrinsics.at("cameras")[0].at("focal_change_percent").get<double>(), -100.0 / 11, 0.6);
  const nlohmann::json spec = nlohmann::json::parse(std::ifstream(ws.dir + "/calibrated/jobs/cluster_000.spec.json"));
  // Since the WCDS keeps only gray vertices that extend the domination, this block's WCDS model
  // is small (8 images) and may stay below the calibration threshold; then the clusters
  // calibrate themselves and the global model adopts the largest cluster's camera. Either way a
  // cluster spec fixes exactly the cameras it carries.
  nlohmann::json fixed = nlohmann::json::array();
  if (spec.contains("cameras"))
    for (const auto& camera : spec.at("cameras")) fixed.push_back(camera.at("camera_id"));
  EXPECT_EQ(spec.at("mapper").at("self_calibration").at("fixed_camera_ids"), fixed);
  // The parallel jobs end their models with intermediate-tolerance BAs (PipelineOptions::full_job_end_ba).
  EXPECT_FALSE(spec.at("mapper").at("full_end_ba").get<bool>());
  // ... and the cluster jobs run without local BAs (PipelineOptions::job_local_ba), the WCDS job with.
  EXPECT_FALSE(spec.at("mapper").at("local_ba").get<bool>());
  const nlohmann::json wcds_spec = nlohmann::json::parse(std::ifstream(ws.dir + "/calibrated/jobs/wcds.spec.json"));
  EXPECT_TRUE(wcds_spec.at("mapper").at("local_ba").get<bool>());
  // PipelineOptions::job_global_ba_growth 0: every job grows by the mapper's global_ba_growth.
  const double growth = IncrementalMapperOptions().global_ba_growth;
  EXPECT_EQ(spec.at("mapper").at("global_ba_growth").get<double>(), growth);
  EXPECT_EQ(wcds_spec.at("mapper").at("global_ba_growth").get<double>(), growth);

  // Today's behaviour, fixed intrinsics from the wrong prior: far worse. Its cluster jobs run a
  // global BA every 40% of growth (--job-global-ba-growth 0.4), the WCDS job every 20%.
  Reconstruction fixed_model;
  const PipelineReport f = run("fixed", false, &fixed_model, 0.4);
  EXPECT_EQ(nlohmann::json::parse(std::ifstream(ws.dir + "/fixed/jobs/cluster_000.spec.json"))
                .at("mapper").at("global_ba_growth").get<double>(), 0.4);
  EXPECT_EQ(nlohmann::json::parse(std::ifstream(ws.dir + "/fixed/jobs/wcds.spec.json"))
                .at("mapper").at("global_ba_growth").get<double>(), growth);
  const ModelComparison fc = CompareToGroundTruth(fixed_model, ws.block.ground_truth, ws.block.gsd_m);
  std::printf("fixed: %zu registered, centre RMSE %.3f GSD, %.3f px\n", fc.num_registered, fc.center_error_rmse_gsd,
              fc.mean_reprojection_error_px);
  if (fc.success) {
    EXPECT_GT(fc.center_error_rmse_gsd, 4 * c.center_error_rmse_gsd);
  }
  testing::RemoveParallelWorkspace(ws);
}

}  // namespace
}  // namespace psfm
