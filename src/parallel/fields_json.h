// JSON of the structs with a field list (core/fields.h): an object of their fields (nested
// structs as objects, enums as their integer), read back field by field with range checks. The
// job specs and results (jobs_json.cc) and the options written into wcds.json use it, so a new
// member reaches the JSON without another hand-written line. Report files whose keys are not the
// member names (stats.json, report.json's "merge") are written and read from their report field
// lists (PSFM_REPORT_FIELDS, core/fields.h) by ReportToJson / ReportFromJson.
#pragma once

#include <cstdint>
#include <limits>
#include <map>
#include <string>
#include <type_traits>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "core/check.h"
#include "core/fields.h"

namespace psfm {

// v as a T. nlohmann's get<int>() of 1e300 is undefined behaviour and get<uint32_t>() of -1 wraps
// silently, so integer fields must hold integers in the field's range.
template <typename T>
T JsonAs(const nlohmann::json& v, const char* key) {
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
void JsonGetEnum(const nlohmann::json& v, const char* key, E* value) {
  const int count = EnumCount(E{});
  const int i = JsonAs<int>(v, key);
  if (i < 0 || i >= count)
    throw InputError(std::string("job spec: '") + key + "' must be in [0, " + std::to_string(count - 1) + "], got " +
                     std::to_string(i));
  *value = static_cast<E>(i);
}

// Fixed-size Eigen column vectors (e.g. Eigen::Vector3d).
template <typename T>
struct IsEigenVector : std::false_type {};
template <typename Scalar, int Rows, int Options, int MaxRows, int MaxCols>
struct IsEigenVector<Eigen::Matrix<Scalar, Rows, 1, Options, MaxRows, MaxCols>> : std::bool_constant<(Rows > 0)> {};
template <typename T>
inline constexpr bool kIsEigenVector = IsEigenVector<T>::value;

// A struct with a field list is an object of its fields, an enum its integer, a fixed-size
// Eigen vector an array of its coefficients.
template <typename T>
nlohmann::json FieldToJson(const T& value) {
  if constexpr (HasFields<T>::value) {
    nlohmann::json j = nlohmann::json::object();
    VisitFields([&j](const char* key, const auto& field) { j[key] = FieldToJson(field); }, value);
    return j;
  } else if constexpr (std::is_enum_v<T>) {
    return static_cast<int>(value);
  } else if constexpr (kIsEigenVector<T>) {
    return std::vector<typename T::Scalar>(value.data(), value.data() + value.size());
  } else {
    return value;
  }
}

// Reads the fields `j` holds into *value; absent ones keep their value (the default). Throws
// InputError naming `key` (or the inner field) for a value of the wrong kind or range.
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
    JsonGetEnum(j, key, value);
  } else if constexpr (kIsEigenVector<T>) {
    if (!j.is_array() || j.size() != static_cast<size_t>(T::RowsAtCompileTime))
      throw InputError(std::string("job spec: '") + key + "' must be an array of " +
                       std::to_string(T::RowsAtCompileTime) + " numbers");
    for (int i = 0; i < T::RowsAtCompileTime; ++i) (*value)[i] = JsonAs<typename T::Scalar>(j[i], key);
  } else {
    *value = JsonAs<T>(j, key);
  }
}

// ---- Report files (PSFM_REPORT_FIELDS): keys "outer/inner" are nested objects ----

template <typename T>
struct IsStdVector : std::false_type {};
template <typename E, typename A>
struct IsStdVector<std::vector<E, A>> : std::true_type {};
template <typename T>
struct IsStdMap : std::false_type {};
template <typename K, typename V, typename C, typename A>
struct IsStdMap<std::map<K, V, C, A>> : std::true_type {};

// The value at `key` ("a/b": j["a"]["b"]), created as null if absent.
inline nlohmann::json& ReportSlot(nlohmann::json& j, const std::string& key) {
  nlohmann::json* at = &j;
  size_t start = 0;
  for (size_t slash = key.find('/'); slash != std::string::npos; start = slash + 1, slash = key.find('/', start))
    at = &(*at)[key.substr(start, slash - start)];
  return (*at)[key.substr(start)];
}
// The value at `key`, or nullptr.
inline const nlohmann::json* ReportFind(const nlohmann::json& j, const std::string& key) {
  const nlohmann::json* at = &j;
  size_t start = 0;
  for (size_t slash = 0; slash != std::string::npos; start = slash + 1) {
    slash = key.find('/', start);
    const std::string part = key.substr(start, slash == std::string::npos ? std::string::npos : slash - start);
    if (!at->is_object() || !at->contains(part)) return nullptr;
    at = &at->at(part);
  }
  return at;
}

// A struct with a report field list is an object of its keys; vectors are arrays, maps objects
// (integer keys as decimal text); anything else as FieldToJson.
template <typename T>
nlohmann::json ReportToJson(const T& value) {
  if constexpr (HasReportFields<T>::value) {
    nlohmann::json j = nlohmann::json::object();
    VisitReportFields([&j](const char* key, const auto& field) { ReportSlot(j, key) = ReportToJson(field); }, value);
    return j;
  } else if constexpr (IsStdVector<T>::value) {
    nlohmann::json j = nlohmann::json::array();
    for (const auto& e : value) j.push_back(ReportToJson(e));
    return j;
  } else if constexpr (IsStdMap<T>::value) {
    nlohmann::json j = nlohmann::json::object();
    for (const auto& [k, v] : value) {
      if constexpr (std::is_same_v<typename T::key_type, std::string>) j[k] = ReportToJson(v);
      else j[std::to_string(k)] = ReportToJson(v);
    }
    return j;
  } else {
    return FieldToJson(value);
  }
}

// Reads what ReportToJson wrote; absent keys keep their value. InputError naming the key for a
// value of the wrong kind.
template <typename T>
void ReportFromJson(const nlohmann::json& j, const char* key, T* value) {
  if constexpr (HasReportFields<T>::value) {
    if (!j.is_object()) throw InputError(std::string("report: '") + key + "' must be an object");
    VisitReportFields(
        [&j](const char* k, auto& field) {
          if (const nlohmann::json* v = ReportFind(j, k)) ReportFromJson(*v, k, &field);
        },
        *value);
  } else if constexpr (IsStdVector<T>::value) {
    if (!j.is_array()) throw InputError(std::string("report: '") + key + "' must be an array");
    value->clear();
    for (const nlohmann::json& e : j) ReportFromJson(e, key, &value->emplace_back());
  } else if constexpr (IsStdMap<T>::value) {
    if (!j.is_object()) throw InputError(std::string("report: '") + key + "' must be an object");
    value->clear();
    for (const auto& [k, v] : j.items()) {
      typename T::key_type id{};
      if constexpr (std::is_same_v<typename T::key_type, std::string>) id = k;
      else if (!k.empty() && k.find_first_not_of("0123456789") == std::string::npos)
        id = JsonAs<typename T::key_type>(nlohmann::json::parse(k), key);
      else
        throw InputError(std::string("report: '") + key + "' keys must be ids, got '" + k + "'");
      ReportFromJson(v, key, &(*value)[id]);
    }
  } else {
    FieldFromJson(j, key, value);
  }
}

}  // namespace psfm
