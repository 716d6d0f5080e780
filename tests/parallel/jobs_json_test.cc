// Job specs and results survive JSON field by field, and every spec field is part of the reuse key.
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include <unistd.h>

#include <gtest/gtest.h>

#include "core/check.h"
#include "parallel/jobs.h"

namespace psfm {
namespace {

namespace fs = std::filesystem;

// Every field differs from its default (checked below), so a field the JSON leaves out comes back
// as its default and fails the comparison.
IncrementalMapperOptions NonDefaultMapperOptions() {
  IncrementalMapperOptions o;
  o.seed = 4242;
  o.num_threads = 3;
  o.min_num_matches = 21;
  o.init_min_num_inliers = 77;
  o.init_min_tri_angle_deg = 6.5;
  o.abs_pose_min_num_inliers = 41;
  o.abs_pose_max_error_px = 5.5;
  o.filter_max_reproj_error_px = 2.75;
  o.filter_min_tri_angle_deg = 0.8;
  o.tri_max_error_px = 3.25;
  o.global_ba_growth = 0.35;
  o.local_ba_num_images = 9;
  o.max_reg_trials = 5;
  o.multiple_models = false;
  o.min_model_size = 7;
  o.init_max_num_trials = 13;
  o.init_max_error_px = 2.5;
  o.local_ba_max_iterations = 17;
  o.min_num_visible_to_try = 55;
  o.ba.loss = LossType::kHuber;
  o.ba.loss_scale_px = 2.25;
  o.ba.refine_intrinsics = true;
  o.ba.max_iterations = 33;
  o.ba.function_tolerance = 3e-7;
  o.ba.solver = BASolver::kIterativeSchur;
  o.ba.sparse_max_images = 777;
  o.ba.num_threads = 2;
  o.ba.dense_max_images = 11;
  o.ba.covisible_dense_max_images = 900;
  o.ba.dense_min_covisibility = 0.45;
  o.ba.parameter_tolerance = 4e-9;
  o.ba.refine_principal_point = true;
  o.self_calibration.enabled = true;
  o.self_calibration.min_num_images = 12;
  o.self_calibration.min_num_observations = 321;
  o.self_calibration.max_focal_ratio = 1.25;
  o.self_calibration.max_abs_k1 = 0.3;
  o.self_calibration.max_abs_k2 = 0.2;
  o.self_calibration.refine_principal_point = true;
  o.self_calibration.max_principal_point_shift = 0.03;
  o.self_calibration.fixed_camera_ids = {2, 5};
  return o;
}

// One entry per field: its name, whether two option sets agree on it, and a copy of it.
struct OptionsField {
  const char* name;
  std::function<bool(const IncrementalMapperOptions&, const IncrementalMapperOptions&)> same;
  std::function<void(IncrementalMapperOptions*, const IncrementalMapperOptions&)> copy;
};
#define PSFM_FIELD(path)                                                              \
  OptionsField{#path, [](const auto& a, const auto& b) { return a.path == b.path; }, \
               [](auto* a, const auto& b) { a->path = b.path; }}
const std::vector<OptionsField>& MapperOptionFields() {
  static const std::vector<OptionsField> fields = {
      PSFM_FIELD(seed), PSFM_FIELD(num_threads), PSFM_FIELD(min_num_matches), PSFM_FIELD(init_min_num_inliers),
      PSFM_FIELD(init_min_tri_angle_deg), PSFM_FIELD(abs_pose_min_num_inliers), PSFM_FIELD(abs_pose_max_error_px),
      PSFM_FIELD(filter_max_reproj_error_px), PSFM_FIELD(filter_min_tri_angle_deg), PSFM_FIELD(tri_max_error_px),
      PSFM_FIELD(global_ba_growth), PSFM_FIELD(local_ba_num_images), PSFM_FIELD(max_reg_trials),
      PSFM_FIELD(multiple_models), PSFM_FIELD(min_model_size), PSFM_FIELD(init_max_num_trials),
      PSFM_FIELD(init_max_error_px), PSFM_FIELD(local_ba_max_iterations), PSFM_FIELD(min_num_visible_to_try),
      PSFM_FIELD(ba.loss), PSFM_FIELD(ba.loss_scale_px), PSFM_FIELD(ba.refine_intrinsics),
      PSFM_FIELD(ba.max_iterations), PSFM_FIELD(ba.function_tolerance), PSFM_FIELD(ba.solver),
      PSFM_FIELD(ba.sparse_max_images), PSFM_FIELD(ba.num_threads), PSFM_FIELD(ba.dense_max_images),
      PSFM_FIELD(ba.covisible_dense_max_images), PSFM_FIELD(ba.dense_min_covisibility),
      PSFM_FIELD(ba.parameter_tolerance), PSFM_FIELD(ba.refine_principal_point),
      PSFM_FIELD(self_calibration.enabled), PSFM_FIELD(self_calibration.min_num_images),
      PSFM_FIELD(self_calibration.min_num_observations), PSFM_FIELD(self_calibration.max_focal_ratio),
      PSFM_FIELD(self_calibration.max_abs_k1), PSFM_FIELD(self_calibration.max_abs_k2),
      PSFM_FIELD(self_calibration.refine_principal_point), PSFM_FIELD(self_calibration.max_principal_point_shift),
      PSFM_FIELD(self_calibration.fixed_camera_ids)};
  return fields;
}
#undef PSFM_FIELD

// The defaults with field k set to its value in NonDefaultMapperOptions.
IncrementalMapperOptions WithOneField(size_t k) {
  IncrementalMapperOptions o;
  MapperOptionFields()[k].copy(&o, NonDefaultMapperOptions());
  return o;
}

TEST(JobJson, NonDefaultValuesDifferFromDefaults) {
  const IncrementalMapperOptions defaults, changed = NonDefaultMapperOptions();
  for (const OptionsField& f : MapperOptionFields()) EXPECT_FALSE(f.same(defaults, changed)) << f.name;
  // One entry per struct member: a new field must be added here (and to jobs_json.cc).
  EXPECT_EQ(MapperOptionsToJson(changed).size(), 21u)
      << "IncrementalMapperOptions has 21 fields (incl. ba, self_calibration)";
  EXPECT_EQ(MapperOptionsToJson(changed).at("ba").size(), 13u) << "BundleAdjustmentOptions has 13 fields";
  EXPECT_EQ(MapperOptionsToJson(changed).at("self_calibration").size(), 9u)
      << "SelfCalibrationOptions has 9 fields";
  EXPECT_NO_THROW(changed.Check());
}

TEST(JobJson, EveryMapperOptionRoundTrips) {
  const IncrementalMapperOptions changed = NonDefaultMapperOptions();
  const IncrementalMapperOptions back = MapperOptionsFromJson(MapperOptionsToJson(changed));
  for (const OptionsField& f : MapperOptionFields()) EXPECT_TRUE(f.same(back, changed)) << f.name;
  // Through text too (what job_spec.json holds).
  const IncrementalMapperOptions parsed =
      MapperOptionsFromJson(nlohmann::json::parse(MapperOptionsToJson(changed).dump()));
  for (const OptionsField& f : MapperOptionFields()) EXPECT_TRUE(f.same(parsed, changed)) << f.name;
}

TEST(JobJson, JobRoundTrips) {
  ReconstructionJob job;
  job.name = "cluster_001";
  job.database_path = "data/db.sqlite";
  job.image_ids = {3, 1, 7};
  job.output_dir = "out/jobs/cluster_001";
  job.mapper = NonDefaultMapperOptions();
  const ReconstructionJob back = JobFromJson(JobToJson(job));
  EXPECT_EQ(back.name, job.name);
  EXPECT_EQ(back.database_path, job.database_path);
  EXPECT_EQ(back.image_ids, job.image_ids);
  EXPECT_EQ(back.output_dir, job.output_dir);
  for (const OptionsField& f : MapperOptionFields()) EXPECT_TRUE(f.same(back.mapper, job.mapper)) << f.name;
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
  JobResult r;
  r.name = "wcds";
  r.success = true;
  r.reused = true;
  r.message = "12/14 images";
  r.model_dir = "out/wcds/sparse";
  r.unregistered = {{4, "no pose"}, {19, "too few matches"}};
  r.stats.time_registration_s = 1.5;
  r.stats.time_triangulation_s = 2.5;
  r.stats.time_local_ba_s = 3.5;
  r.stats.time_global_ba_s = 4.5;
  r.stats.time_total_s = 12.25;
  r.stats.num_local_ba = 6;
  r.stats.num_global_ba = 7;
  r.stats.num_local_ba_iterations = 80;
  r.stats.num_global_ba_iterations = 90;
  r.stats.num_registration_failures = 3;
  r.stats.num_initial_pair_trials = 2;
  r.stats.num_points_merged = 123;
  r.stats.num_points_filtered = 456;
  r.num_images = 14;
  r.num_registered = 12;
  r.num_points3D = 3456;
  r.num_models = 2;
  r.time_s = 13.75;
  r.peak_memory_bytes = size_t{3} << 30;
  const nlohmann::json j = JobResultToJson(r);
  EXPECT_EQ(j.at("stats").size(), 13u) << "MapperStats has 13 fields";
  const JobResult b = JobResultFromJson(nlohmann::json::parse(j.dump()));
  EXPECT_EQ(b.name, r.name);
  EXPECT_EQ(b.success, r.success);
  EXPECT_EQ(b.reused, r.reused);
  EXPECT_EQ(b.message, r.message);
  EXPECT_EQ(b.model_dir, r.model_dir);
  EXPECT_EQ(b.unregistered, r.unregistered);
  EXPECT_EQ(b.stats.time_registration_s, r.stats.time_registration_s);
  EXPECT_EQ(b.stats.time_triangulation_s, r.stats.time_triangulation_s);
  EXPECT_EQ(b.stats.time_local_ba_s, r.stats.time_local_ba_s);
  EXPECT_EQ(b.stats.time_global_ba_s, r.stats.time_global_ba_s);
  EXPECT_EQ(b.stats.time_total_s, r.stats.time_total_s);
  EXPECT_EQ(b.stats.num_local_ba, r.stats.num_local_ba);
  EXPECT_EQ(b.stats.num_global_ba, r.stats.num_global_ba);
  EXPECT_EQ(b.stats.num_local_ba_iterations, r.stats.num_local_ba_iterations);
  EXPECT_EQ(b.stats.num_global_ba_iterations, r.stats.num_global_ba_iterations);
  EXPECT_EQ(b.stats.num_registration_failures, r.stats.num_registration_failures);
  EXPECT_EQ(b.stats.num_initial_pair_trials, r.stats.num_initial_pair_trials);
  EXPECT_EQ(b.stats.num_points_merged, r.stats.num_points_merged);
  EXPECT_EQ(b.stats.num_points_filtered, r.stats.num_points_filtered);
  EXPECT_EQ(b.num_images, r.num_images);
  EXPECT_EQ(b.num_registered, r.num_registered);
  EXPECT_EQ(b.num_points3D, r.num_points3D);
  EXPECT_EQ(b.num_models, r.num_models);
  EXPECT_EQ(b.time_s, r.time_s);
  EXPECT_EQ(b.peak_memory_bytes, r.peak_memory_bytes);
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
  for (size_t k = 0; k < MapperOptionFields().size(); ++k) {
    ReconstructionJob changed = job;
    changed.mapper = WithOneField(k);
    ASSERT_FALSE(MapperOptionFields()[k].same(changed.mapper, job.mapper)) << MapperOptionFields()[k].name;
    EXPECT_FALSE(LoadJobResult(changed).has_value()) << MapperOptionFields()[k].name << " is not in the reuse key";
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
