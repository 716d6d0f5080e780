// The pipeline with its jobs run elsewhere (JobExecutor), as --executor slurm does it: a
// plan-only run writes every spec (the cluster specs naming the WCDS job for the intrinsics),
// the specs run one by one from their files in any order, and a merge run that only loads
// finished jobs gives the threaded run's model. A merge with one job missing merges nothing.
// Job contract: the plan-only run, the jobs and the merge open the database immutable (as the
// Slurm and MPI runs do): no -wal/-shm files appear and the file does not change by one byte.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <unistd.h>
#include <string>

#include <gtest/gtest.h>

#include "core/check.h"
#include "parallel/pipeline.h"
#include "testing/parallel_scene.h"
#include "testing/parallel_workspace.h"

namespace psfm {
namespace {

namespace fs = std::filesystem;

// Loads each finished job; a missing one throws (the merge of --executor slurm).
std::vector<JobResult> LoadFinished(const std::vector<ReconstructionJob>& jobs, const ProgressCallback&) {
  std::vector<JobResult> results;
  for (const ReconstructionJob& job : jobs) {
    std::optional<JobResult> r = LoadJobResult(job);
    if (!r) throw InputError("job " + job.name + " is not finished");
    results.push_back(std::move(*r));
  }
  return results;
}

std::string FileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

TEST(PipelineExecutor, DatabaseModeOfClusterRuns) {
  const fs::path dir = fs::temp_directory_path() / ("psfm_db_mode_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  PipelineOptions o;
  o.output_dir = dir.string();
  o.database_path = (dir / "database.db").string();
  EXPECT_EQ(PipelineDatabaseMode(o), DatabaseMode::kReadOnly);  // threads: next to a possible writer
  o.immutable_database = true;
  EXPECT_EQ(PipelineDatabaseMode(o), DatabaseMode::kImmutable);  // Slurm / MPI runs, the merge job
  std::ofstream((dir / "database.db-wal").string()) << "";       // an empty -wal (a closed reader)
  EXPECT_EQ(PipelineDatabaseMode(o), DatabaseMode::kImmutable);
  std::ofstream((dir / "database.db-wal").string()) << "not checkpointed";
  EXPECT_EQ(PipelineDatabaseMode(o), DatabaseMode::kReadOnly);  // immutable would not see that content
  o.image_dir = dir.string();
  EXPECT_EQ(PipelineDatabaseMode(o), DatabaseMode::kCreate);  // extraction writes it
  fs::remove_all(dir);
}

TEST(PipelineExecutor, PlannedSpecsRunApartAndMergedGiveTheThreadedModel) {
  SyntheticBlockOptions block;
  block.num_images = 40;
  block.points_per_image = 250;
  block.seed = 11;
  const testing::ParallelWorkspace ws = testing::MakeParallelWorkspace(block, "executor");
  auto options = [&](const std::string& out) {
    PipelineOptions o;
    o.database_path = ws.database_path;
    o.output_dir = ws.dir + "/" + out;
    o.clustering.cluster_size = 15;
    o.num_threads = 2;
    o.seed = 5;
    o.mapper.self_calibration.enabled = true;
    return o;
  };
  Reconstruction threaded;
  const PipelineReport t = RunReconstructionPipeline(options("threads"), &threaded);
  ASSERT_TRUE(t.success) << t.message;
  // The threaded run read it kReadOnly, which leaves an empty -wal and a -shm; from here on the
  // runs are the cluster runs' (immutable) and must create neither.
  for (const char* ext : {"-wal", "-shm"}) fs::remove(ws.database_path + ext);
  const std::string db_bytes = FileBytes(ws.database_path);
  ASSERT_FALSE(db_bytes.empty());
  auto cluster_options = [&](const std::string& out) {
    PipelineOptions o = options(out);
    o.immutable_database = true;
    return o;
  };

  JobExecutor plan_only;
  plan_only.plan_only = true;
  Reconstruction none;
  const PipelineReport plan = RunReconstructionPipeline(cluster_options("apart"), &none, {}, plan_only);
  ASSERT_TRUE(plan.success) << plan.message;
  ASSERT_GE(plan.planned_jobs.size(), 3u);
  EXPECT_TRUE(plan.wcds_job_first);
  EXPECT_EQ(plan.planned_jobs[0].name, "wcds");
  for (size_t j = 1; j < plan.planned_jobs.size(); ++j)
    EXPECT_EQ(plan.planned_jobs[j].calibration_job, plan.planned_jobs[0].output_dir);
  EXPECT_FALSE(fs::exists(options("apart").output_dir + "/sparse"));
  EXPECT_FALSE(fs::exists(options("apart").output_dir + "/report.json"));

  // The WCDS job first, then the clusters last to first, each from its spec file. A cluster
  // cannot start before the WCDS job it takes its intrinsics from.
  auto run_spec = [](const ReconstructionJob& job) {
    std::ifstream in(job.output_dir + ".spec.json");
    return RunReconstructionJob(JobFromJson(nlohmann::json::parse(in)));
  };
  EXPECT_THROW(run_spec(plan.planned_jobs[1]), InputError);
  EXPECT_TRUE(run_spec(plan.planned_jobs[0]).success);
  for (size_t j = plan.planned_jobs.size() - 1; j >= 1; --j) EXPECT_TRUE(run_spec(plan.planned_jobs[j]).success);

  JobExecutor merge_only;
  merge_only.run_jobs = LoadFinished;
  // One job folder missing: the merge throws before writing any output.
  const std::string moved = plan.planned_jobs[1].output_dir;
  fs::rename(moved, moved + ".aside");
  Reconstruction partial;
  EXPECT_THROW(RunReconstructionPipeline(cluster_options("apart"), &partial, {}, merge_only), InputError);
  EXPECT_FALSE(fs::exists(options("apart").output_dir + "/sparse"));
  fs::rename(moved + ".aside", moved);

  Reconstruction merged;
  const PipelineReport m = RunReconstructionPipeline(cluster_options("apart"), &merged, {}, merge_only);
  ASSERT_TRUE(m.success) << m.message;
  EXPECT_FALSE(fs::exists(ws.database_path + "-wal"));
  EXPECT_FALSE(fs::exists(ws.database_path + "-shm"));
  EXPECT_TRUE(FileBytes(ws.database_path) == db_bytes) << "a cluster run changed the database file";
  EXPECT_EQ(NumRegisteredImages(merged), NumRegisteredImages(threaded));
  EXPECT_EQ(merged.points3D.size(), threaded.points3D.size());
  const double distance = testing::MaxCenterDistance(merged, threaded);
  std::printf("jobs apart vs threads: %zu jobs, %zu registered, camera centres within %.3g m\n",
              plan.planned_jobs.size(), NumRegisteredImages(merged), distance);
  EXPECT_LT(distance, 1e-6);  // measured 2e-14 to 5e-14 m (round-off); 1e-6 m is issue 15's bound
  testing::RemoveParallelWorkspace(ws);
}

}  // namespace
}  // namespace psfm
