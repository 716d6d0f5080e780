// One field list per options/stats struct. Next to a struct, PSFM_VISIT_FIELDS(Type) { ... }
// names every member once, in declaration order:
//
//   PSFM_VISIT_FIELDS(BundleAdjustmentOptions) { PSFM_FIELD(loss); PSFM_FIELD(max_iterations); }
//
// which defines VisitFields(visit, s...): visit("loss", s.loss...) for one instance or several
// in lockstep (e.g. to compare two), and FieldListName(const Type*) = "Type" (the prefix of the
// struct's Check() messages, "<Type>.<member> must be ...", which the CLI replaces by flags: tools/field_flags.h). The JSON
// (parallel/fields_json.h), the job reuse key, the CLI flags and the round-trip tests are driven by these lists, so a new member
// is added in one place and cannot be forgotten by one of them (tests/parallel/jobs_json_test.cc, option_fields_test.cc count).
#pragma once

#include <type_traits>
#include <utility>

namespace psfm {

#define PSFM_VISIT_FIELDS(Type)                                                                     \
  inline constexpr const char* FieldListName(const Type*) { return #Type; }                         \
  template <typename Visitor, typename... S>                                                        \
  inline std::enable_if_t<(sizeof...(S) > 0) && (std::is_same_v<std::remove_const_t<S>, Type> && ...)> \
  VisitFields(Visitor&& visit, S&... s)
#define PSFM_FIELD(member) visit(#member, s.member...)

// True for the types with a field list.
struct NoFieldVisitor {
  template <typename... F>
  void operator()(const char*, F&...) const {}
};
template <typename T, typename = void>
struct HasFields : std::false_type {};
template <typename T>
struct HasFields<T, std::void_t<decltype(VisitFields(NoFieldVisitor{}, std::declval<T&>()))>> : std::true_type {};

}  // namespace psfm
