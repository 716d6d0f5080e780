// JSON of the structs with a field list (core/fields.h): an object of their fields (nested
// structs as objects, enums as their integer), read back field by field with range checks. The
// job specs and results (jobs_json.cc) and the options written into wcds.json use it, so a new
// member reaches the JSON without another hand-written line.
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <type_traits>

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

// A struct with a field list is an object of its fields, an enum its integer.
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
  } else {
    *value = JsonAs<T>(j, key);
  }
}

}  // namespace psfm
