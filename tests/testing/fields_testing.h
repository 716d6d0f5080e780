// Test helpers over the field lists (core/fields.h): how many members a struct has, a value
// with every leaf field (or only the k-th) changed from its default, and the names of the
// leaf fields where two values differ, for field-by-field round-trip tests.
#pragma once

#include <map>
#include <set>
#include <string>
#include <tuple>
#include <type_traits>
#include <vector>

#include <Eigen/Core>

#include "core/fields.h"
#include "core/types.h"

namespace psfm::fields_testing {

// Number of members of an aggregate: the largest n for which T{x1, ..., xn} compiles with
// values convertible to anything.
struct AnyField {
  template <typename T>
  operator T() const;
};
template <typename T, typename Args, typename = void>
struct BraceConstructible : std::false_type {};
template <typename T, typename... A>
struct BraceConstructible<T, std::tuple<A...>, std::void_t<decltype(T{std::declval<A>()...})>> : std::true_type {};
template <typename T, typename... A>
constexpr size_t MemberCount() {
  if constexpr (BraceConstructible<T, std::tuple<A..., AnyField>>::value) return MemberCount<T, A..., AnyField>();
  else return sizeof...(A);
}

template <typename T>
size_t NumListedFields(const T& value) {
  size_t n = 0;
  VisitFields([&n](const char*, const auto&) { ++n; }, value);
  return n;
}

// Calls leaf(path, field) for every field that has no field list of its own, depth first.
template <typename T, typename Leaf>
void ForEachLeaf(T* value, const std::string& prefix, Leaf&& leaf) {
  VisitFields(
      [&](const char* name, auto& field) {
        using F = std::remove_reference_t<decltype(field)>;
        if constexpr (HasFields<F>::value) ForEachLeaf(&field, prefix + name + ".", leaf);
        else leaf(prefix + name, field);
      },
      *value);
}

// A value different from `v` of the same type.
template <typename F>
F Changed(const F& v) {
  if constexpr (std::is_same_v<F, bool>) return !v;
  else if constexpr (std::is_enum_v<F>) return static_cast<F>((static_cast<int>(v) + 1) % EnumCount(F{}));
  else if constexpr (std::is_integral_v<F>) return static_cast<F>(v + 3);
  else if constexpr (std::is_floating_point_v<F>) return v * 1.5 + 0.25;
  else if constexpr (std::is_same_v<F, std::string>) return v + "_changed";
  else if constexpr (std::is_same_v<F, std::set<camera_t>>) return {2, 5};
  else if constexpr (std::is_same_v<F, Eigen::Vector3d>) return (v.array() * 1.5 + 0.25).matrix();
  else static_assert(sizeof(F) == 0, "add a non-default value for this field type");
}

// The defaults with every leaf field changed (k < 0), or only the k-th leaf.
template <typename T>
T NonDefault(int k = -1) {
  T value{};
  int i = 0;
  ForEachLeaf(&value, "", [&](const std::string&, auto& field) {
    if (k < 0 || i == k) field = Changed(field);
    ++i;
  });
  return value;
}

template <typename T>
std::vector<std::string> LeafNames() {
  T value{};
  std::vector<std::string> names;
  ForEachLeaf(&value, "", [&](const std::string& name, const auto&) { names.push_back(name); });
  return names;
}

// Names of the leaf fields where a and b differ (both visited in lockstep).
template <typename T>
void CollectDiffering(const T& a, const T& b, const std::string& prefix, std::vector<std::string>* names) {
  VisitFields(
      [&](const char* name, const auto& fa, const auto& fb) {
        using F = std::decay_t<decltype(fa)>;
        if constexpr (HasFields<F>::value) CollectDiffering(fa, fb, prefix + name + ".", names);
        else if (!(fa == fb)) names->push_back(prefix + name);
      },
      a, b);
}
template <typename T>
std::vector<std::string> DifferingFields(const T& a, const T& b) {
  std::vector<std::string> names;
  CollectDiffering(a, b, "", &names);
  return names;
}

// ---- Report field lists (PSFM_REPORT_FIELDS) ----

template <typename T>
struct IsVectorOrMap : std::false_type {};
template <typename E>
struct IsVectorOrMap<std::vector<E>> : std::true_type {};
template <typename K, typename V>
struct IsVectorOrMap<std::map<K, V>> : std::true_type {};

// Every reported field of *value changed from its default; a vector or map gets one element
// with every reported field changed.
template <typename T>
void ChangeReported(T* value) {
  if constexpr (HasReportFields<T>::value) {
    VisitReportFields([](const char*, auto& field) { ChangeReported(&field); }, *value);
  } else if constexpr (IsVectorOrMap<T>::value) {
    if constexpr (std::is_same_v<T, std::vector<typename T::value_type>>) {
      ChangeReported(&value->emplace_back());
    } else {
      ChangeReported(&(*value)[Changed(typename T::key_type{})]);
    }
  } else {
    *value = Changed(*value);
  }
}

// The keys where a and b differ, "key[i]/inner" inside vectors and maps.
template <typename T>
void CollectDifferingReported(const T& a, const T& b, const std::string& key, std::vector<std::string>* names) {
  if constexpr (HasReportFields<T>::value) {
    VisitReportFields(
        [&](const char* k, const auto& fa, const auto& fb) {
          CollectDifferingReported(fa, fb, key.empty() ? k : key + "/" + k, names);
        },
        a, b);
  } else if constexpr (IsVectorOrMap<T>::value) {
    if (a.size() != b.size()) return names->push_back(key + "[size]");
    for (auto ia = a.begin(), ib = b.begin(); ia != a.end(); ++ia, ++ib) {
      if constexpr (std::is_same_v<T, std::vector<typename T::value_type>>) {
        CollectDifferingReported(*ia, *ib, key + "[]", names);
      } else {
        if (!(ia->first == ib->first)) names->push_back(key + "[key]");
        CollectDifferingReported(ia->second, ib->second, key + "[]", names);
      }
    }
  } else if (!(a == b)) {
    names->push_back(key);
  }
}
template <typename T>
std::vector<std::string> DifferingReported(const T& a, const T& b) {
  std::vector<std::string> names;
  CollectDifferingReported(a, b, "", &names);
  return names;
}

}  // namespace psfm::fields_testing
