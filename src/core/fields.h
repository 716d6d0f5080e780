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
// The fields of a base class, first (a struct derived from one with a field list, e.g.
// AbsoluteBundleAdjustmentOptions : BundleAdjustmentOptions).
#define PSFM_BASE_FIELDS(Base) VisitFields(visit, static_cast<::psfm::FieldsLike<S, Base>&>(s)...)

// Base with the constness of S.
template <typename S, typename Base>
using FieldsLike = std::conditional_t<std::is_const_v<S>, const Base, Base>;

// A report file's field list, where its JSON keys differ from the member names (stats.json of
// psfm map, the "merge" section of report.json): each entry names the member (a path into a
// nested struct is allowed) and its key, "outer/inner" for a key in a nested object:
//
//   PSFM_REPORT_FIELDS(MapperStats) { PSFM_KEY(time_total_s, "time_s/mapper_total"); ... }
//
// defines VisitReportFields(visit, s...) as VisitFields above; parallel/fields_json.h writes and
// reads the file's JSON from it (ReportToJson, ReportFromJson).
#define PSFM_REPORT_FIELDS(Type)                                                                    \
  template <typename Visitor, typename... S>                                                        \
  inline std::enable_if_t<(sizeof...(S) > 0) && (std::is_same_v<std::remove_const_t<S>, Type> && ...)> \
  VisitReportFields(Visitor&& visit, S&... s)
#define PSFM_KEY(member, key) visit(key, s.member...)

// True for the types with a field list.
struct NoFieldVisitor {
  template <typename... F>
  void operator()(const char*, F&...) const {}
};
template <typename T, typename = void>
struct HasFields : std::false_type {};
template <typename T>
struct HasFields<T, std::void_t<decltype(VisitFields(NoFieldVisitor{}, std::declval<T&>()))>> : std::true_type {};
// True for the types with a report field list.
template <typename T, typename = void>
struct HasReportFields : std::false_type {};
template <typename T>
struct HasReportFields<T, std::void_t<decltype(VisitReportFields(NoFieldVisitor{}, std::declval<T&>()))>>
    : std::true_type {};

}  // namespace psfm
