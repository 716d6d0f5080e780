// The FieldFlag tables of tools/option_flags.h bind every flag to the field they name:
// each flag given a non-default value on the command line sets exactly its field, field by
// field, and FieldFlagNames gives the "<Struct>.<member>" text of the Check() errors.
// GCC 12 at -O3 reports SurveyOptions' std::string members as maybe used uninitialized where a
// value-initialized SurveyOptions{} is inlined (a false positive: every member has an initializer).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <algorithm>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include <gtest/gtest.h>

#include "features/extraction.h"
#include "features/matcher.h"
#include "georef/georeference.h"
#include "parallel/match_graph.h"
#include "parallel/normalized_cut.h"
#include "parallel/pipeline.h"
#include "parallel/wcds.h"
#include "retrieval/pair_selection.h"
#include "synth/model_compare.h"
#include "synth/survey.h"
#include "synth/synthetic_block.h"
#include "testing/fields_testing.h"
#include "tools/executor.h"
#include "tools/option_flags.h"

namespace psfm::cli {
namespace {

using namespace psfm::fields_testing;

// The value of the member at `path` of s, as command-line text.
template <typename S>
std::string ValueText(S& s, const std::string& path) {
  std::string text;
  detail::VisitPath(s, path, [&](const char*, const char*, auto& member) {
    using M = std::remove_reference_t<decltype(member)>;
    std::ostringstream out;
    out.precision(17);
    if constexpr (std::is_enum_v<M>) out << static_cast<int>(member);
    else if constexpr (std::is_arithmetic_v<M> && !std::is_same_v<M, bool>) out << member;  // a bool: no value
    else if constexpr (std::is_same_v<M, std::string>) out << member;
    text = out.str();
  });
  return text;
}

// Parses every flag of `table` with the value of NonDefault<S>() and checks that exactly the
// table's fields changed, to those values.
template <typename S>
void ExpectFlagsSetTheirFields(const std::vector<FieldFlag>& table) {
  S expected = NonDefault<S>();
  S parsed{};
  CLI::App app;
  AddFieldFlags(app, &parsed, table);
  std::vector<std::string> args = {"psfm"};
  std::vector<std::string> fields;
  for (const FieldFlag& f : table) {
    args.push_back(f.flag[0] == '!' ? f.flag.substr(1) : f.flag);  // "!--no-x": CLI11's negated flag
    const std::string value = ValueText(expected, f.field);
    if (!value.empty()) args.push_back(value);
    fields.push_back(f.field);
  }
  std::vector<const char*> argv;
  for (const std::string& a : args) argv.push_back(a.c_str());
  app.parse(static_cast<int>(argv.size()), argv.data());
  std::vector<std::string> changed = DifferingFields(parsed, S{});
  std::sort(changed.begin(), changed.end());
  std::sort(fields.begin(), fields.end());
  EXPECT_EQ(changed, fields);
  for (const std::string& f : fields) EXPECT_EQ(ValueText(parsed, f), ValueText(expected, f)) << f;
}

TEST(FieldFlags, SharedTablesSetTheirFields) {
  ExpectFlagsSetTheirFields<ExtractionOptions>(ExtractionFieldFlags());
  ExpectFlagsSetTheirFields<MatchGraphOptions>(MatchGraphFieldFlags());
  ExpectFlagsSetTheirFields<WcdsOptions>(WcdsFieldFlags());
  ExpectFlagsSetTheirFields<NormalizedCutOptions>(ClusteringFieldFlags());
  ExpectFlagsSetTheirFields<RetrievalOptions>(RetrievalFieldFlags());
  ExpectFlagsSetTheirFields<GeoreferenceOptions>(GeoreferenceFieldFlags());
  ExpectFlagsSetTheirFields<GeoreferenceOptions>(GcpImageSizeFieldFlags());
}

TEST(FieldFlags, CommandTablesSetTheirFields) {
  for (const auto* table : {&SurveyFieldFlags(), &SurveyImageFieldFlags(), &SurveySeedFieldFlags()})
    ExpectFlagsSetTheirFields<SurveyOptions>(*table);
  for (const auto* table : {&BlockSizeFieldFlags(), &BlockFieldFlags(), &BlockSeedFieldFlags()})
    ExpectFlagsSetTheirFields<SyntheticBlockOptions>(*table);
  ExpectFlagsSetTheirFields<ModelCompareOptions>(CompareFieldFlags());
  ExpectFlagsSetTheirFields<MatchingOptions>(MatchFieldFlags());
  for (const auto* table : {&PipelineInputFieldFlags(), &PipelineSeedFieldFlags(), &PipelineCalibrationFieldFlags()})
    ExpectFlagsSetTheirFields<PipelineOptions>(*table);
  for (const auto* table : {&SlurmWaitFieldFlags(), &SlurmJobFieldFlags(), &SlurmShardFieldFlags()})
    ExpectFlagsSetTheirFields<SlurmOptions>(*table);
}

// SlurmOptions (a tools struct: no JSON) lists every member, and its tables expose all of them.
TEST(FieldFlags, SlurmTablesExposeEveryField) {
  EXPECT_EQ(NumListedFields(SlurmOptions{}), MemberCount<SlurmOptions>());
  size_t n = 0;
  for (const auto* table : {&SlurmWaitFieldFlags(), &SlurmJobFieldFlags(), &SlurmShardFieldFlags()}) n += table->size();
  EXPECT_EQ(n, LeafNames<SlurmOptions>().size());
}

TEST(FieldFlags, NamesAreThoseOfTheCheckMessages) {
  const auto names = FieldFlagNames<ExtractionOptions>(ExtractionFieldFlags());
  ASSERT_EQ(names.size(), 4u);
  EXPECT_EQ(names[0], std::make_pair(std::string("ExtractionOptions.camera_file"), std::string("--camera")));
  EXPECT_EQ(names[1], std::make_pair(std::string("SiftOptions.max_num_features"), std::string("--max-features")));
  EXPECT_EQ(FieldFlagNames<MatchGraphOptions>(MatchGraphFieldFlags())[0].first, "MatchGraphOptions.min_num_inliers");
  // A nested field is named by the struct that holds it (the prefix of that struct's Check()).
  const auto georef = FieldFlagNames<GeoreferenceOptions>(GeoreferenceFieldFlags());
  EXPECT_EQ(georef[0], std::make_pair(std::string("GeoreferenceOptions.gcp_sigma_m"), std::string("--gcp-sigma-m")));
  EXPECT_EQ(georef[3], std::make_pair(std::string("RansacOptions.max_error"), std::string("--gps-inlier-m")));
  EXPECT_EQ(FieldFlagNames<SurveyOptions>(SurveyFieldFlags())[1].first, "FlightPlanOptions.image_width");
  // reconstruct's flags on PipelineOptions keep the names of the nested structs' Check() messages.
  const auto seed = FieldFlagNames<PipelineOptions>(PipelineSeedFieldFlags());
  EXPECT_EQ(seed[0], std::make_pair(std::string("PipelineOptions.seed"), std::string("--seed")));
  EXPECT_EQ(seed[1], std::make_pair(std::string("AlignmentOptions.max_error_px"), std::string("--merge-max-error")));
  const auto calibration = FieldFlagNames<PipelineOptions>(PipelineCalibrationFieldFlags());
  EXPECT_EQ(calibration[0].first, "SelfCalibrationOptions.refine_principal_point");
  EXPECT_EQ(calibration[1].first, "GpsAlignmentOptions.prior_sigma_m");
  EXPECT_EQ(calibration[2].first, "GpsPairOptions.num_neighbors");
  EXPECT_EQ(FieldFlagNames<MatchingOptions>(MatchFieldFlags()).back(),
            std::make_pair(std::string("MatchingOptions.guided_matching"), std::string("--guided")));
  EXPECT_THROW(FieldFlagNames<WcdsOptions>({{"no_such_field", "--x", ""}}), std::logic_error);
}

}  // namespace
}  // namespace psfm::cli
