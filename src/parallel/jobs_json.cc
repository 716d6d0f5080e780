// JSON (de)serialisation of job specs and results (declared in jobs.h).
#include <cstdint>
#include <limits>
#include <sstream>
#include <type_traits>

#include "core/check.h"
#include "parallel/jobs.h"

namespace psfm {
namespace {

// v as a T. nlohmann's get<int>() of 1e300 is undefined behaviour and get<uint32_t>() of -1 wraps
// silently, so integer fields must hold integers in the field's range.
template <typename T>
T As(const nlohmann::json& v, const char* key) {
  if constexpr (std::is_integral_v<T> && !std::is_same_v<T, bool>) {
    const bool fits = v.is_number_unsigned()
                          ? v.get<uint64_t>() <= static_cast<uint64_t>(std::numeric_limits<T>::max())
                          : v.is_number_integer() && v.get<int64_t>() >= static_cast<int64_t>(std::numeric_limits<T>::min()) &&
                                (v.get<int64_t>() < 0 ||
                                 static_cast<uint64_t>(v.get<int64_t>()) <= static_cast<uint64_t>(std::numeric_limits<T>::max()));
    if (!fits)
      throw InputError(std::string("job spec: '") + key + "' must be an integer in [" +
                       std::to_string(std::numeric_limits<T>::min()) + ", " +
                       std::to_string(std::numeric_limits<T>::max()) + "], got " + v.dump());
  }
  return v.get<T>();
}

template <typename T>
void Get(const nlohmann::json& j, const char* key, T* value) {
  if (j.contains(key)) *value = As<T>(j.at(key), key);
}

// An enum stored as its integer value; values outside [0, count) are rejected.
template <typename E>
void GetEnum(const nlohmann::json& j, const char* key, int count, E* value) {
  int v = static_cast<int>(*value);
  Get(j, key, &v);
  if (v < 0 || v >= count)
    throw InputError(std::string("job spec: '") + key + "' must be in [0, " + std::to_string(count - 1) + "], got " +
                     std::to_string(v));
  *value = static_cast<E>(v);
}

nlohmann::json BaToJson(const BundleAdjustmentOptions& o) {
  return {{"loss", static_cast<int>(o.loss)}, {"loss_scale_px", o.loss_scale_px},
          {"refine_intrinsics", o.refine_intrinsics}, {"refine_principal_point", o.refine_principal_point},
          {"max_iterations", o.max_iterations},
          {"function_tolerance", o.function_tolerance}, {"solver", static_cast<int>(o.solver)},
          {"sparse_max_images", o.sparse_max_images}, {"num_threads", o.num_threads},
          {"dense_max_images", o.dense_max_images}, {"covisible_dense_max_images", o.covisible_dense_max_images},
          {"dense_min_covisibility", o.dense_min_covisibility}, {"parameter_tolerance", o.parameter_tolerance}};
}

BundleAdjustmentOptions BaFromJson(const nlohmann::json& j) {
  BundleAdjustmentOptions o;
  GetEnum(j, "loss", 3, &o.loss);      // LossType: trivial, Huber, Cauchy
  GetEnum(j, "solver", 4, &o.solver);  // BASolver: auto, sparse Schur, iterative Schur, dense Schur
  Get(j, "loss_scale_px", &o.loss_scale_px);
  Get(j, "refine_intrinsics", &o.refine_intrinsics);
  Get(j, "refine_principal_point", &o.refine_principal_point);
  Get(j, "max_iterations", &o.max_iterations);
  Get(j, "function_tolerance", &o.function_tolerance);
  Get(j, "sparse_max_images", &o.sparse_max_images);
  Get(j, "num_threads", &o.num_threads);
  Get(j, "dense_max_images", &o.dense_max_images);
  Get(j, "covisible_dense_max_images", &o.covisible_dense_max_images);
  Get(j, "dense_min_covisibility", &o.dense_min_covisibility);
  Get(j, "parameter_tolerance", &o.parameter_tolerance);
  return o;
}

nlohmann::json SelfCalibrationToJson(const SelfCalibrationOptions& o) {
  return {{"enabled", o.enabled},
          {"min_num_images", o.min_num_images},
          {"min_num_observations", o.min_num_observations},
          {"max_focal_ratio", o.max_focal_ratio},
          {"max_abs_k1", o.max_abs_k1},
          {"max_abs_k2", o.max_abs_k2},
          {"refine_principal_point", o.refine_principal_point},
          {"max_principal_point_shift", o.max_principal_point_shift},
          {"fixed_camera_ids", o.fixed_camera_ids}};
}

SelfCalibrationOptions SelfCalibrationFromJson(const nlohmann::json& j) {
  SelfCalibrationOptions o;
  Get(j, "enabled", &o.enabled);
  Get(j, "min_num_images", &o.min_num_images);
  Get(j, "min_num_observations", &o.min_num_observations);
  Get(j, "max_focal_ratio", &o.max_focal_ratio);
  Get(j, "max_abs_k1", &o.max_abs_k1);
  Get(j, "max_abs_k2", &o.max_abs_k2);
  Get(j, "refine_principal_point", &o.refine_principal_point);
  Get(j, "max_principal_point_shift", &o.max_principal_point_shift);
  Get(j, "fixed_camera_ids", &o.fixed_camera_ids);
  return o;
}

}  // namespace

nlohmann::json CameraToJson(const Camera& c) {
  return {{"camera_id", c.camera_id}, {"width", c.width}, {"height", c.height}, {"params", c.params}};
}

Camera CameraFromJson(const nlohmann::json& j) {
  Camera c;
  c.camera_id = j.at("camera_id").get<camera_t>();
  c.width = j.at("width").get<int>();
  c.height = j.at("height").get<int>();
  c.params = j.at("params").get<std::array<double, kNumBrownParams>>();
  return c;
}

nlohmann::json MapperOptionsToJson(const IncrementalMapperOptions& o) {
  return {{"seed", o.seed},
          {"num_threads", o.num_threads},
          {"min_num_matches", o.min_num_matches},
          {"init_min_num_inliers", o.init_min_num_inliers},
          {"init_min_tri_angle_deg", o.init_min_tri_angle_deg},
          {"abs_pose_min_num_inliers", o.abs_pose_min_num_inliers},
          {"abs_pose_max_error_px", o.abs_pose_max_error_px},
          {"filter_max_reproj_error_px", o.filter_max_reproj_error_px},
          {"filter_min_tri_angle_deg", o.filter_min_tri_angle_deg},
          {"tri_max_error_px", o.tri_max_error_px},
          {"global_ba_growth", o.global_ba_growth},
          {"local_ba_num_images", o.local_ba_num_images},
          {"max_reg_trials", o.max_reg_trials},
          {"multiple_models", o.multiple_models},
          {"min_model_size", o.min_model_size},
          {"init_max_num_trials", o.init_max_num_trials},
          {"init_max_error_px", o.init_max_error_px},
          {"local_ba_max_iterations", o.local_ba_max_iterations},
          {"min_num_visible_to_try", o.min_num_visible_to_try},
          {"ba", BaToJson(o.ba)},
          {"self_calibration", SelfCalibrationToJson(o.self_calibration)}};
}

IncrementalMapperOptions MapperOptionsFromJson(const nlohmann::json& j) {
  IncrementalMapperOptions o;
  Get(j, "seed", &o.seed);
  Get(j, "num_threads", &o.num_threads);
  Get(j, "min_num_matches", &o.min_num_matches);
  Get(j, "init_min_num_inliers", &o.init_min_num_inliers);
  Get(j, "init_min_tri_angle_deg", &o.init_min_tri_angle_deg);
  Get(j, "abs_pose_min_num_inliers", &o.abs_pose_min_num_inliers);
  Get(j, "abs_pose_max_error_px", &o.abs_pose_max_error_px);
  Get(j, "filter_max_reproj_error_px", &o.filter_max_reproj_error_px);
  Get(j, "filter_min_tri_angle_deg", &o.filter_min_tri_angle_deg);
  Get(j, "tri_max_error_px", &o.tri_max_error_px);
  Get(j, "global_ba_growth", &o.global_ba_growth);
  Get(j, "local_ba_num_images", &o.local_ba_num_images);
  Get(j, "max_reg_trials", &o.max_reg_trials);
  Get(j, "multiple_models", &o.multiple_models);
  Get(j, "min_model_size", &o.min_model_size);
  Get(j, "init_max_num_trials", &o.init_max_num_trials);
  Get(j, "init_max_error_px", &o.init_max_error_px);
  Get(j, "local_ba_max_iterations", &o.local_ba_max_iterations);
  Get(j, "min_num_visible_to_try", &o.min_num_visible_to_try);
  if (j.contains("ba")) o.ba = BaFromJson(j.at("ba"));
  if (j.contains("self_calibration")) o.self_calibration = SelfCalibrationFromJson(j.at("self_calibration"));
  return o;
}

nlohmann::json JobToJson(const ReconstructionJob& job) {
  nlohmann::json j = {{"name", job.name},
                      {"database_path", job.database_path},
                      {"image_ids", job.image_ids},
                      {"output_dir", job.output_dir},
                      {"mapper", MapperOptionsToJson(job.mapper)}};
  if (!job.cameras.empty()) {
    j["cameras"] = nlohmann::json::array();
    for (const auto& [id, camera] : job.cameras) j["cameras"].push_back(CameraToJson(camera));
  }
  if (!job.calibration_job.empty()) j["calibration_job"] = job.calibration_job;
  return j;
}

ReconstructionJob JobFromJson(const nlohmann::json& j) {
  for (const char* key : {"name", "database_path", "image_ids", "output_dir"})
    if (!j.contains(key)) throw InputError(std::string("job spec: missing field '") + key + "'");
  ReconstructionJob job;
  try {
    job.name = j.at("name").get<std::string>();
    job.database_path = j.at("database_path").get<std::string>();
    const nlohmann::json& ids = j.at("image_ids");
    if (!ids.is_array()) throw InputError("job spec: 'image_ids' must be an array of image ids");
    for (const nlohmann::json& id : ids) job.image_ids.push_back(As<image_t>(id, "image_ids"));
    job.output_dir = j.at("output_dir").get<std::string>();
    if (j.contains("mapper")) job.mapper = MapperOptionsFromJson(j.at("mapper"));
    if (j.contains("cameras"))
      for (const auto& c : j.at("cameras")) {
        const Camera camera = CameraFromJson(c);
        job.cameras[camera.camera_id] = camera;
      }
    if (j.contains("calibration_job")) job.calibration_job = j.at("calibration_job").get<std::string>();
  } catch (const nlohmann::json::exception& e) {
    throw InputError(std::string("job spec: ") + e.what());
  }
  return job;
}

nlohmann::json JobResultToJson(const JobResult& r) {
  nlohmann::json unregistered = nlohmann::json::object();
  for (const auto& [id, why] : r.unregistered) unregistered[std::to_string(id)] = why;
  return {{"name", r.name},
          {"success", r.success},
          {"reused", r.reused},
          {"message", r.message},
          {"model_dir", r.model_dir},
          {"num_images", r.num_images},
          {"num_registered", r.num_registered},
          {"num_points3D", r.num_points3D},
          {"num_models", r.num_models},
          {"time_s", r.time_s},
          {"peak_memory_bytes", r.peak_memory_bytes},
          {"stats",
           {{"time_registration_s", r.stats.time_registration_s},
            {"time_triangulation_s", r.stats.time_triangulation_s},
            {"time_local_ba_s", r.stats.time_local_ba_s},
            {"time_global_ba_s", r.stats.time_global_ba_s},
            {"time_total_s", r.stats.time_total_s},
            {"num_local_ba", r.stats.num_local_ba},
            {"num_global_ba", r.stats.num_global_ba},
            {"num_local_ba_iterations", r.stats.num_local_ba_iterations},
            {"num_global_ba_iterations", r.stats.num_global_ba_iterations},
            {"num_registration_failures", r.stats.num_registration_failures},
            {"num_initial_pair_trials", r.stats.num_initial_pair_trials},
            {"num_points_merged", r.stats.num_points_merged},
            {"num_points_filtered", r.stats.num_points_filtered}}},
          {"unregistered", unregistered}};
}

JobResult JobResultFromJson(const nlohmann::json& j) {
  JobResult r;
  r.name = j.value("name", "");
  r.success = j.value("success", false);
  r.reused = j.value("reused", false);
  r.message = j.value("message", "");
  r.model_dir = j.value("model_dir", "");
  r.num_images = j.value("num_images", size_t{0});
  r.num_registered = j.value("num_registered", size_t{0});
  r.num_points3D = j.value("num_points3D", size_t{0});
  r.num_models = j.value("num_models", size_t{0});
  r.time_s = j.value("time_s", 0.0);
  r.peak_memory_bytes = j.value("peak_memory_bytes", size_t{0});
  if (j.contains("stats")) {
    const auto& s = j.at("stats");
    r.stats.time_registration_s = s.value("time_registration_s", 0.0);
    r.stats.time_triangulation_s = s.value("time_triangulation_s", 0.0);
    r.stats.time_local_ba_s = s.value("time_local_ba_s", 0.0);
    r.stats.time_global_ba_s = s.value("time_global_ba_s", 0.0);
    r.stats.time_total_s = s.value("time_total_s", 0.0);
    r.stats.num_local_ba = s.value("num_local_ba", 0);
    r.stats.num_global_ba = s.value("num_global_ba", 0);
    r.stats.num_local_ba_iterations = s.value("num_local_ba_iterations", 0);
    r.stats.num_global_ba_iterations = s.value("num_global_ba_iterations", 0);
    r.stats.num_registration_failures = s.value("num_registration_failures", 0);
    r.stats.num_initial_pair_trials = s.value("num_initial_pair_trials", 0);
    r.stats.num_points_merged = s.value("num_points_merged", size_t{0});
    r.stats.num_points_filtered = s.value("num_points_filtered", size_t{0});
  }
  if (j.contains("unregistered"))
    for (const auto& [id, why] : j.at("unregistered").items())
      r.unregistered[static_cast<image_t>(std::stoul(id))] = why.get<std::string>();
  return r;
}

}  // namespace psfm
