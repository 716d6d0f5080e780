#include "parallel/jobs.h"

#include <algorithm>
#include <filesystem>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <utility>

#include <gtest/gtest.h>

#include "core/check.h"
#include "testing/parallel_scene.h"
#include "testing/parallel_workspace.h"

namespace psfm {
namespace {

namespace fs = std::filesystem;

std::set<image_t> RegisteredIds(const Reconstruction& rec) {
  std::set<image_t> ids;
  for (const auto& [id, image] : rec.images)
    if (image.registered) ids.insert(id);
  return ids;
}

class JobsTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    SyntheticBlockOptions options;
    options.num_images = 20;
    options.points_per_image = 600;
    options.seed = 11;
    workspace_ = new testing::ParallelWorkspace(testing::MakeParallelWorkspace(options, "jobs"));
  }
  static void TearDownTestSuite() {
    testing::RemoveParallelWorkspace(*workspace_);
    delete workspace_;
  }
  static ReconstructionJob Job(const std::string& name, std::vector<image_t> ids) {
    ReconstructionJob job;
    job.name = name;
    job.database_path = workspace_->database_path;
    job.image_ids = std::move(ids);
    job.mapper.seed = 5;
    job.output_dir = workspace_->dir + "/jobs/" + name;
    return job;
  }
  static std::vector<image_t> AllIds() {
    std::vector<image_t> ids;
    for (const auto& kv : workspace_->block.input.images) ids.push_back(kv.first);
    return ids;
  }
  static testing::ParallelWorkspace* workspace_;
};
testing::ParallelWorkspace* JobsTest::workspace_ = nullptr;

TEST_F(JobsTest, RunsWritesAndResumes) {
  const ReconstructionJob job = Job("all", AllIds());
  const JobResult first = RunReconstructionJob(job);
  ASSERT_TRUE(first.success) << first.message;
  EXPECT_FALSE(first.reused);
  EXPECT_GE(first.num_registered, AllIds().size() - 1);
  EXPECT_TRUE(fs::exists(fs::path(job.output_dir) / "job.json"));
  EXPECT_TRUE(fs::exists(fs::path(job.output_dir) / "sparse" / "0" / "images.bin"));
  EXPECT_FALSE(fs::exists(job.output_dir + ".tmp"));

  const JobResult second = RunReconstructionJob(job);
  EXPECT_TRUE(second.reused);
  EXPECT_NE(second.message.find("reused"), std::string::npos);
  ASSERT_EQ(second.models.size(), first.models.size());
  // Same images registered (MaxCenterDistance only compares the common ones), same poses.
  EXPECT_EQ(RegisteredIds(second.models[0]), RegisteredIds(first.models[0]));
  EXPECT_EQ(testing::MaxCenterDistance(first.models[0], second.models[0]), 0.0);
  EXPECT_EQ(second.models[0].points3D.size(), first.models[0].points3D.size());

  // A different spec in the same folder is not reused.
  ReconstructionJob other = job;
  other.mapper.seed = 6;
  EXPECT_FALSE(LoadJobResult(other).has_value());
}

TEST_F(JobsTest, FailedJobDoesNotStopOthers) {
  std::vector<image_t> ids = AllIds();
  ReconstructionJob good = Job("good", {ids.begin(), ids.begin() + ids.size() / 2});
  ReconstructionJob missing_db = Job("missing_db", ids);
  missing_db.database_path = workspace_->dir + "/no_such.db";
  ReconstructionJob lonely = Job("lonely", {ids.front()});  // one image: no model
  const std::vector<JobResult> results = RunReconstructionJobs({good, missing_db, lonely}, 2);
  ASSERT_EQ(results.size(), 3u);
  EXPECT_TRUE(results[0].success) << results[0].message;
  EXPECT_FALSE(results[1].success);
  EXPECT_NE(results[1].message.find("job failed"), std::string::npos);
  EXPECT_FALSE(results[2].success);
  EXPECT_EQ(results[2].name, "lonely");
}

TEST_F(JobsTest, SameResultForAnyThreadCount) {
  std::vector<image_t> ids = AllIds();
  std::vector<ReconstructionJob> a, b;
  for (int k = 0; k < 2; ++k) {
    std::vector<image_t> half(ids.begin() + k * ids.size() / 2, ids.begin() + (k + 1) * ids.size() / 2);
    a.push_back(Job("t1_" + std::to_string(k), half));
    b.push_back(Job("t2_" + std::to_string(k), half));
  }
  const size_t half_size = ids.size() / 2;
  const std::vector<JobResult> one = RunReconstructionJobs(a, 1);
  const std::vector<JobResult> two = RunReconstructionJobs(b, 2);
  for (int k = 0; k < 2; ++k) {
    ASSERT_EQ(one[k].models.size(), two[k].models.size());
    ASSERT_FALSE(one[k].models.empty());
    EXPECT_GE(one[k].num_registered, 0.9 * half_size) << k;
    EXPECT_EQ(RegisteredIds(one[k].models[0]), RegisteredIds(two[k].models[0])) << k;
    // Same images and points, centres equal to 1 nm: bit-equal in all but about 1 of 60 runs
    // under load, where a centre differed by 1.6e-13 to 3.8e-13 m (a last-bit difference in
    // one BA, then carried on). Not found yet: valgrind (no uninitialised read), TSan (no race),
    // no BLAS or CHOLMOD call in these jobs (gdb), 120 alternating 1- and 2-thread runs equal.
    EXPECT_LE(testing::MaxCenterDistance(one[k].models[0], two[k].models[0]), 1e-9) << k;
    EXPECT_EQ(one[k].num_points3D, two[k].num_points3D);
  }
}

// A lone job (the incremental mode) passes its mapper's progress through, up to every image;
// concurrent jobs report only the "jobs" stage.
TEST_F(JobsTest, LoneJobReportsMapperProgress) {
  std::mutex mutex;
  std::map<std::string, std::pair<size_t, size_t>> last;  // stage -> (done, total)
  const ProgressCallback record = [&](const std::string& stage, size_t done, size_t total) {
    std::lock_guard<std::mutex> lock(mutex);
    last[stage] = {std::max(last[stage].first, done), total};
  };
  const std::vector<image_t> ids = AllIds();
  const std::vector<JobResult> lone = RunReconstructionJobs({Job("progress_lone", ids)}, 1, record);
  ASSERT_TRUE(lone[0].success) << lone[0].message;
  ASSERT_TRUE(last.count("map"));
  EXPECT_EQ(last["map"].second, ids.size());
  EXPECT_EQ(last["map"].first, lone[0].num_registered);
  EXPECT_EQ(last["jobs"], std::make_pair(size_t{1}, size_t{1}));

  last.clear();
  const std::vector<image_t> half(ids.begin(), ids.begin() + ids.size() / 2);
  RunReconstructionJobs({Job("progress_a", half), Job("progress_b", {half.begin(), half.end() - 1})}, 2, record);
  EXPECT_FALSE(last.count("map"));
  EXPECT_EQ(last["jobs"], std::make_pair(size_t{2}, size_t{2}));
}

// JSON round trips of specs and results: jobs_json_test.cc.

}  // namespace
}  // namespace psfm
