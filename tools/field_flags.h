// CLI flags from the field lists (core/fields.h): a command names each exposed option field
// once, with its flag and help text, in a FieldFlag table; AddFieldFlags binds the flags to the
// struct's members through its field list, and FieldFlagNames gives the (library name, flag)
// pairs of CommandSpec::flags, so Check() errors name the flag ("--min-num-matches", not
// "IncrementalMapperOptions.min_num_matches").
#pragma once

#include <initializer_list>
#include <memory>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>

#include "core/fields.h"

namespace psfm::cli {

struct FieldFlag {
  std::string field;  // member path in the field list, e.g. "min_num_matches", "self_calibration.enabled"
  std::string flag;   // e.g. "--min-num-matches"; a bool member becomes a flag without a value, which
                      // sets it true, or false for a flag written "!--no-x" (CLI11's negated flag)
  std::string help;
};

namespace detail {

// Calls on_leaf(struct_name, leaf_name, member) for the member at `path` of s; false if none.
template <typename S, typename F>
bool VisitPath(S& s, const std::string& path, F&& on_leaf) {
  const size_t dot = path.find('.');
  const std::string head = path.substr(0, dot);
  bool found = false;
  VisitFields(
      [&](const char* name, auto& member) {
        using M = std::remove_reference_t<decltype(member)>;
        if (found || head != name) return;
        if constexpr (HasFields<M>::value) {
          if (dot != std::string::npos) found = VisitPath(member, path.substr(dot + 1), on_leaf);
        } else if (dot == std::string::npos) {
          on_leaf(FieldListName(static_cast<const S*>(nullptr)), name, member);
          found = true;
        }
      },
      s);
  return found;
}

inline std::logic_error NoSuchField(const std::string& field) {
  return std::logic_error("FieldFlag: '" + field + "' is not in the field list");
}

}  // namespace detail

// One CLI option (or flag, for bool members) per entry, bound to the member of *s; throws
// std::logic_error for an entry that names no field (caught by every cli test).
template <typename S>
void AddFieldFlags(CLI::App& app, S* s, const std::vector<FieldFlag>& table) {
  for (const FieldFlag& f : table) {
    const bool found = detail::VisitPath(*s, f.field, [&](const char*, const char*, auto& member) {
      using M = std::remove_reference_t<decltype(member)>;
      if constexpr (std::is_same_v<M, bool>)
        app.add_flag(f.flag, member, f.help);
      else if constexpr (std::is_arithmetic_v<M> || std::is_enum_v<M> || std::is_same_v<M, std::string>)
        app.add_option(f.flag, member, f.help);
      else  // e.g. an Eigen vector
        throw std::logic_error("FieldFlag: '" + f.field + "' is not a number, enum, string or bool");
    });
    if (!found) throw detail::NoSuchField(f.field);
  }
}

// ("<Struct>.<leaf>", flag) per entry, Struct being the struct that holds the leaf (the prefix
// of its Check() messages).
template <typename S>
std::vector<std::pair<std::string, std::string>> FieldFlagNames(const std::vector<FieldFlag>& table) {
  std::vector<std::pair<std::string, std::string>> out;
  const auto s = std::make_unique<S>();  // on the heap: GCC 12 warns of a large one on the stack (maybe-uninitialized)
  for (const FieldFlag& f : table) {
    const bool found = detail::VisitPath(*s, f.field, [&](const char* owner, const char* leaf, auto&) {
      out.emplace_back(std::string(owner) + "." + leaf, f.flag[0] == '!' ? f.flag.substr(1) : f.flag);
    });
    if (!found) throw detail::NoSuchField(f.field);
  }
  return out;
}

// The FieldFlagNames of several tables, in order, for one CommandSpec::flags.
inline std::vector<std::pair<std::string, std::string>> JoinFlagNames(
    std::initializer_list<std::vector<std::pair<std::string, std::string>>> lists) {
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& names : lists) out.insert(out.end(), names.begin(), names.end());
  return out;
}

}  // namespace psfm::cli
