// The field lists of the extraction, matching, retrieval, match-graph, WCDS, clustering and GPS options
// (core/fields.h) name every member, and every field survives the JSON of the field lists
// (parallel/fields_json.h) with a non-default value, compared field by field. The CLI side of
// the same lists is tested in tests/tools/field_flags_test.cc.
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "core/check.h"
#include "features/extraction.h"
#include "features/matcher.h"
#include "features/sift.h"
#include "parallel/fields_json.h"
#include "parallel/gps_alignment.h"
#include "parallel/match_graph.h"
#include "parallel/normalized_cut.h"
#include "parallel/run_report.h"
#include "parallel/wcds.h"
#include "retrieval/gps_pairs.h"
#include "retrieval/inverted_index.h"
#include "retrieval/kmeans.h"
#include "retrieval/pair_selection.h"
#include "retrieval/vocab_tree.h"
#include "testing/fields_testing.h"

namespace psfm {
namespace {

using namespace psfm::fields_testing;

template <typename T>
class OptionFields : public ::testing::Test {};

using OptionTypes =
    ::testing::Types<SiftOptions, ExtractionOptions, VocabTreeOptions, KMeansOptions, InvertedIndexOptions,
                     RetrievalOptions, AutoTreeOptions, GpsPairOptions, MatchGraphOptions, WcdsOptions,
                     NormalizedCutOptions, GpsAlignmentOptions, FeatureMatchingOptions, TwoViewOptions,
                     MatchingOptions, StageRecord, ModelMetrics>;
TYPED_TEST_SUITE(OptionFields, OptionTypes);

TYPED_TEST(OptionFields, ListNamesEveryMember) {
  EXPECT_EQ(NumListedFields(TypeParam{}), MemberCount<TypeParam>());
  EXPECT_FALSE(LeafNames<TypeParam>().empty());
}

TYPED_TEST(OptionFields, NonDefaultValuesDifferFromDefaults) {
  EXPECT_EQ(DifferingFields(NonDefault<TypeParam>(), TypeParam{}), LeafNames<TypeParam>());
}

TYPED_TEST(OptionFields, EveryFieldRoundTripsThroughJson) {
  const TypeParam changed = NonDefault<TypeParam>();
  TypeParam back;
  FieldFromJson(nlohmann::json::parse(FieldToJson(changed).dump()), "options", &back);
  EXPECT_EQ(DifferingFields(back, changed), std::vector<std::string>{});
  // One field at a time: only that one changes in the JSON and comes back.
  const std::vector<std::string> names = LeafNames<TypeParam>();
  for (size_t k = 0; k < names.size(); ++k) {
    const TypeParam one = NonDefault<TypeParam>(static_cast<int>(k));
    EXPECT_NE(FieldToJson(one), FieldToJson(TypeParam{})) << names[k];
    TypeParam b;
    FieldFromJson(FieldToJson(one), "options", &b);
    EXPECT_EQ(DifferingFields(b, TypeParam{}), std::vector<std::string>{names[k]});
  }
}

TEST(OptionFields, NestedStructsAreObjectsOfTheirFields) {
  EXPECT_EQ(LeafNames<ExtractionOptions>().front(), "sift.max_num_features");
  EXPECT_EQ(LeafNames<AutoTreeOptions>().front(), "tree.branching");
  EXPECT_EQ(FieldToJson(AutoTreeOptions{}).at("tree").at("branching"), 10);
  EXPECT_EQ(FieldListName(static_cast<const NormalizedCutOptions*>(nullptr)), std::string("NormalizedCutOptions"));
}

// GpsAlignmentReport's list leaves out georef (its own JSON, written only on success).
TEST(OptionFields, GpsAlignmentReportRoundTrips) {
  EXPECT_EQ(NumListedFields(GpsAlignmentReport{}) + 1, MemberCount<GpsAlignmentReport>());
  const GpsAlignmentReport changed = NonDefault<GpsAlignmentReport>();
  ASSERT_EQ(DifferingFields(changed, GpsAlignmentReport{}), LeafNames<GpsAlignmentReport>());
  GpsAlignmentReport back;
  FieldFromJson(nlohmann::json::parse(changed.ToJson().dump()), "gps_alignment", &back);
  EXPECT_EQ(DifferingFields(back, changed), std::vector<std::string>{});
}

// report.json keeps its keys: the fields plus the derived figures.
TEST(OptionFields, ReportJsonKeys) {
  std::vector<std::string> keys;
  const nlohmann::json stage = StageToJson(StageRecord{});
  for (const auto& [key, value] : stage.items()) keys.push_back(key);
  EXPECT_EQ(keys, (std::vector<std::string>{"name", "peak_memory_bytes", "peak_memory_mb", "skipped", "summary",
                                            "time_s"}));
  ModelMetrics m = NonDefault<ModelMetrics>();
  const nlohmann::json j = MetricsToJson(m);
  EXPECT_EQ(j.size(), 8u);
  EXPECT_DOUBLE_EQ(j.at("registered_ratio").get<double>(), double(m.num_registered) / m.num_images);
  ModelMetrics back;
  FieldFromJson(j, "table2", &back);
  EXPECT_EQ(DifferingFields(back, m), std::vector<std::string>{});
}

// The InputError text of o.Check() after set(&o), or "no error".
template <typename T, typename Set>
std::string CheckMessage(Set set) {
  T options;
  set(&options);
  try {
    options.Check();
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

// Check() names the field by its field-list path ("<Struct>.<member> must be ..."), the text
// the CLI replaces by the flag.
TEST(OptionFields, CheckNamesTheFieldByStructAndMember) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {CheckMessage<SiftOptions>([](SiftOptions* o) { o->max_image_size = 4; }), "SiftOptions.max_image_size"},
      {CheckMessage<ExtractionOptions>([](ExtractionOptions* o) { o->min_image_side_px = 0; }),
       "ExtractionOptions.min_image_side_px"},
      {CheckMessage<RetrievalOptions>([](RetrievalOptions* o) { o->min_top_k = 0; }), "RetrievalOptions.min_top_k"},
      {CheckMessage<AutoTreeOptions>([](AutoTreeOptions* o) { o->tree.depth = 0; }), "VocabTreeOptions.depth"},
      {CheckMessage<AutoTreeOptions>([](AutoTreeOptions* o) { o->tree.depth = 10; }),
       "VocabTreeOptions.branching ^ VocabTreeOptions.depth"},
      {CheckMessage<AutoTreeOptions>([](AutoTreeOptions* o) { o->max_descriptors = 0; }),
       "AutoTreeOptions.max_descriptors"},
      {CheckMessage<GpsPairOptions>([](GpsPairOptions* o) { o->num_neighbors = 0; }), "GpsPairOptions.num_neighbors"},
      {CheckMessage<MatchGraphOptions>([](MatchGraphOptions* o) { o->edge_weight_ratio = 2; }),
       "MatchGraphOptions.edge_weight_ratio"},
      {CheckMessage<WcdsOptions>([](WcdsOptions* o) { o->vertex_weight_ratio = -1; }), "WcdsOptions.vertex_weight_ratio"},
      {CheckMessage<NormalizedCutOptions>([](NormalizedCutOptions* o) { o->eigen_tolerance = 0; }),
       "NormalizedCutOptions.eigen_tolerance"},
      {CheckMessage<GpsAlignmentOptions>([](GpsAlignmentOptions* o) { o->prior_sigma_m = -1; }),
       "GpsAlignmentOptions.prior_sigma_m"},
  };
  for (const auto& [message, field] : cases) EXPECT_EQ(message.rfind(field + " must be", 0), 0u) << message;
}

// wcds.json holds the WCDS options through their field list.
TEST(OptionFields, WcdsJsonHoldsTheOptions) {
  const MatchGraph graph = MakeGraphFromEdges(3, {{{0, 1}, 0.5}, {{1, 2}, 0.7}});
  WcdsOptions options = NonDefault<WcdsOptions>();
  options.vertex_weight_ratio = 0.25;
  const nlohmann::json j = WcdsToJson(graph, ExtractWcds(graph, options), options);
  WcdsOptions back;
  FieldFromJson(j, "wcds", &back);
  EXPECT_EQ(DifferingFields(back, options), std::vector<std::string>{});
  EXPECT_EQ(j.at("num_images"), 3);
}

}  // namespace
}  // namespace psfm
