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

// An enum stored as its integer value; values outside [0, EnumCount) are rejected.
template <typename E>
void GetEnum(const nlohmann::json& v, const char* key, E* value) {
  const int count = EnumCount(E{});
  const int i = As<int>(v, key);
  if (i < 0 || i >= count)
    throw InputError(std::string("job spec: '") + key + "' must be in [0, " + std::to_string(count - 1) + "], got " +
                     std::to_string(i));
  *value = static_cast<E>(i);
}

// A struct with a field list (core/fields.h) is an object of its fields, an enum its integer.
template <typename T>
nlohmann::json FieldToJson(const T& value) {
  if constexpr (HasFields<T>::value) {
    nlohmann::json j = nlohmann::json::object();
    VisitFields([&j](const char* key, const auto& field) { j[key] = FieldToJson(field); }, value);
    return j;
  } else if constexpr (std::is_enum_v<T>) {
    return static_cast<int>(value);
  } else {
    return value;
  }
}

// Reads the fields `j` holds into *value; absent ones keep their value (the default).
template <typename T>
void FieldFromJson(const nlohmann::json& j, const char* key, T* value) {
  if constexpr (HasFields<T>::value) {
    if (!j.is_object()) throw InputError(std::string("job spec: '") + key + "' must be an object");
    VisitFields(
        [&j](const char* k, auto& field) {
          if (j.contains(k)) FieldFromJson(j.at(k), k, &field);
        },
        *value);
  } else if constexpr (std::is_enum_v<T>) {
    GetEnum(j, key, value);
  } else {
    *value = As<T>(j, key);
  }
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
