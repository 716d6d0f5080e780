// Job specs and results survive JSON field by field, and every spec field is part of the reuse
// key. Driven by the structs' field lists (core/fields.h): every leaf field is set to a
// non-default value automatically, so a new member cannot be left out of the JSON or the test;
// MemberCount checks that the field lists name every member.
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <unistd.h>

#include <gtest/gtest.h>

#include "core/check.h"
#include "core/fields.h"
#include "parallel/jobs.h"
#include "testing/fields_testing.h"

namespace psfm {
namespace {

namespace fs = std::filesystem;
using namespace psfm::fields_testing;

TEST(JobJson, FieldListsNameEveryMember) {
  EXPECT_EQ(NumListedFields(IncrementalMapperOptions{}), MemberCount<IncrementalMapperOptions>());
  EXPECT_EQ(NumListedFields(BundleAdjustmentOptions{}), MemberCount<BundleAdjustmentOptions>());
  EXPECT_EQ(NumListedFields(CeresBundleAdjustmentOptions{}), MemberCount<CeresBundleAdjustmentOptions>());
  EXPECT_EQ(NumListedFields(SelfCalibrationOptions{}), MemberCount<SelfCalibrationOptions>());
  EXPECT_EQ(NumListedFields(MapperStats{}), MemberCount<MapperStats>());
  // JobResult's list leaves out the models (kept in the folder) and unregistered (by image id).
  EXPECT_EQ(NumListedFields(JobResult{}) + 2, MemberCount<JobResult>());
}

TEST(JobJson, NonDefaultValuesDifferFromDefaults) {
  EXPECT_EQ(DifferingFields(NonDefault<IncrementalMapperOptions>(), IncrementalMapperOptions{}),
            LeafNames<IncrementalMapperOptions>());
  EXPECT_EQ(DifferingFields(NonDefault<JobResult>(), JobResult{}), LeafNames<JobResult>());
  EXPECT_GE(LeafNames<IncrementalMapperOptions>().size(), 40u);
}

TEST(JobJson, EveryMapperOptionRoundTrips) {
  const IncrementalMapperOptions changed = NonDefault<IncrementalMapperOptions>();
  EXPECT_EQ(DifferingFields(MapperOptionsFromJson(MapperOptionsToJson(changed)), changed),
            std::vector<std::string>{});
  // Through text too (what job_spec.json holds).
  EXPECT_EQ(DifferingFields(MapperOptionsFromJson(nlohmann::json::parse(MapperOptionsToJson(changed).dump())), changed),
            std::vector<std::string>{});
}

TEST(JobJson, BadValuesNameTheField) {
  nlohmann::json j = MapperOptionsToJson(IncrementalMapperOptions{});
  j["ba"]["loss"] = 7;
  EXPECT_THROW(MapperOptionsFromJson(j), InputError);
  j = MapperOptionsToJson(IncrementalMapperOptions{});
  j["min_num_matches"] = 1e300;
  try {
    MapperOptionsFromJson(j);
    ADD_FAILURE() << "no exception";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("min_num_matches"), std::string::npos) << e.what();
  }
}

TEST(JobJson, JobRoundTrips) {
  ReconstructionJob job;
  job.name = "cluster_001";
  job.database_path = "data/db.sqlite";
  job.image_ids = {3, 1, 7};
  job.output_dir = "out/jobs/cluster_001";
  job.mapper = NonDefault<IncrementalMapperOptions>();
  const ReconstructionJob back = JobFromJson(JobToJson(job));
  EXPECT_EQ(back.name, job.name);
  EXPECT_EQ(back.database_path, job.database_path);
  EXPECT_EQ(back.image_ids, job.image_ids);
  EXPECT_EQ(back.output_dir, job.output_dir);
  EXPECT_EQ(DifferingFields(back.mapper, job.mapper), std::vector<std::string>{});
  for (const char* key : {"name", "database_path", "image_ids", "output_dir"}) {
    nlohmann::json j = JobToJson(job);
    j.erase(key);
    EXPECT_THROW(JobFromJson(j), InputError) << key;
  }
  nlohmann::json wrong_type = JobToJson(job);
  wrong_type["image_ids"] = "3,1,7";
  EXPECT_THROW(JobFromJson(wrong_type), InputError);
}

TEST(JobJson, EveryResultFieldRoundTrips) {
  JobResult r = NonDefault<JobResult>();
  r.unregistered = {{4, "no pose"}, {19, "too few matches"}};
  const JobResult b = JobResultFromJson(nlohmann::json::parse(JobResultToJson(r).dump()));
  EXPECT_EQ(DifferingFields(b, r), std::vector<std::string>{});
  EXPECT_EQ(b.unregistered, r.unregistered);
}

// A finished folder is reused only for the same spec: changing any one mapper option (or the
// image list or database) makes LoadJobResult refuse it.
TEST(JobJson, EverySpecFieldIsPartOfTheReuseKey) {
  const fs::path dir = fs::temp_directory_path() / ("psfm_jobs_json_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir / "job");
  ReconstructionJob job;
  job.name = "key";
  job.database_path = "db.sqlite";
  job.image_ids = {1, 2, 3};
  job.output_dir = (dir / "job").string();
  JobResult done;
  done.name = job.name;
  done.message = "no model";
  {
    std::ofstream out(dir / "job" / "job.json");
    out << nlohmann::json{{"spec", JobToJson(job)}, {"result", JobResultToJson(done)}}.dump();
  }
  ASSERT_TRUE(LoadJobResult(job).has_value());
  const std::vector<std::string> names = LeafNames<IncrementalMapperOptions>();
  for (size_t k = 0; k < names.size(); ++k) {
    ReconstructionJob changed = job;
    changed.mapper = NonDefault<IncrementalMapperOptions>(static_cast<int>(k));
    ASSERT_EQ(DifferingFields(changed.mapper, job.mapper), std::vector<std::string>{names[k]});
    EXPECT_FALSE(LoadJobResult(changed).has_value()) << names[k] << " is not in the reuse key";
  }
  ReconstructionJob other_images = job;
  other_images.image_ids = {1, 2};
  EXPECT_FALSE(LoadJobResult(other_images).has_value());
  ReconstructionJob other_calibration = job;
  other_calibration.calibration_job = (dir / "wcds").string();
  EXPECT_FALSE(LoadJobResult(other_calibration).has_value());
  EXPECT_EQ(JobFromJson(JobToJson(other_calibration)).calibration_job, other_calibration.calibration_job);
  EXPECT_FALSE(JobToJson(job).contains("calibration_job"));  // older specs stay as they were
  ReconstructionJob other_db = job;
  other_db.database_path = "other.sqlite";
  EXPECT_FALSE(LoadJobResult(other_db).has_value());
  fs::remove_all(dir);
}

}  // namespace
}  // namespace psfm
