// JSON (de)serialisation of job specs and results (declared in jobs.h).
#include <sstream>

#include "core/check.h"
#include "parallel/jobs.h"

namespace psfm {
namespace {

template <typename T>
void Get(const nlohmann::json& j, const char* key, T* value) {
  if (j.contains(key)) *value = j.at(key).get<T>();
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
  int loss = static_cast<int>(o.loss), solver = static_cast<int>(o.solver);
  Get(j, "loss", &loss);
  Get(j, "solver", &solver);
  o.loss = static_cast<LossType>(loss);
  o.solver = static_cast<BASolver>(solver);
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
  return j;
}

ReconstructionJob JobFromJson(const nlohmann::json& j) {
  for (const char* key : {"name", "database_path", "image_ids", "output_dir"})
    if (!j.contains(key)) throw InputError(std::string("job spec: missing field '") + key + "'");
  ReconstructionJob job;
  try {
    job.name = j.at("name").get<std::string>();
    job.database_path = j.at("database_path").get<std::string>();
    job.image_ids = j.at("image_ids").get<std::vector<image_t>>();
    job.output_dir = j.at("output_dir").get<std::string>();
    if (j.contains("mapper")) job.mapper = MapperOptionsFromJson(j.at("mapper"));
    if (j.contains("cameras"))
      for (const auto& c : j.at("cameras")) {
        const Camera camera = CameraFromJson(c);
        job.cameras[camera.camera_id] = camera;
      }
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
            {"num_global_ba_iterations", r.stats.num_global_ba_iterations}}},
          {"unregistered", unregistered}};
}

}  // namespace psfm
