// JSON (de)serialisation of job specs and results (declared in jobs.h).
#include "core/check.h"
#include "parallel/fields_json.h"
#include "parallel/jobs.h"

namespace psfm {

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

nlohmann::json MapperOptionsToJson(const IncrementalMapperOptions& o) { return FieldToJson(o); }

IncrementalMapperOptions MapperOptionsFromJson(const nlohmann::json& j) {
  IncrementalMapperOptions o;
  FieldFromJson(j, "mapper", &o);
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
    for (const nlohmann::json& id : ids) job.image_ids.push_back(JsonAs<image_t>(id, "image_ids"));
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
  nlohmann::json j = FieldToJson(r);
  nlohmann::json unregistered = nlohmann::json::object();
  for (const auto& [id, why] : r.unregistered) unregistered[std::to_string(id)] = why;
  j["unregistered"] = unregistered;
  return j;
}

JobResult JobResultFromJson(const nlohmann::json& j) {
  JobResult r;
  try {
    FieldFromJson(j, "result", &r);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(std::string("job result: ") + e.what());
  }
  if (j.contains("unregistered"))
    for (const auto& [id, why] : j.at("unregistered").items())
      r.unregistered[static_cast<image_t>(std::stoul(id))] = why.get<std::string>();
  return r;
}

}  // namespace psfm
