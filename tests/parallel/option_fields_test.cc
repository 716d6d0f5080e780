// The field lists of the extraction, matching (with guided matching and the OpenCV estimators),
// retrieval, match-graph, WCDS, clustering, GPS, merging (alignment, resection, track
// completion), pipeline, geo-referencing, synthetic-data and comparison options (core/fields.h) name every member, and every field survives the JSON of the field lists
// (parallel/fields_json.h) with a non-default value, compared field by field. The CLI side of
// the same lists is tested in tests/tools/field_flags_test.cc.
// GCC 12 at -O3 reports SurveyOptions' std::string members as maybe used uninitialized where a
// value-initialized SurveyOptions{} is inlined (a false positive: every member has an initializer).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <map>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "core/check.h"
#include "features/extraction.h"
#include "features/guided_matching.h"
#include "features/matcher.h"
#include "features/sift.h"
#include "geometry/opencv_adapter.h"
#include "geometry/ransac.h"
#include "geometry/triangulation.h"
#include "georef/georeference.h"
#include "mapper/mapper_options.h"
#include "parallel/fields_json.h"
#include "parallel/gps_alignment.h"
#include "parallel/match_graph.h"
#include "parallel/merging.h"
#include "parallel/normalized_cut.h"
#include "parallel/pipeline.h"
#include "parallel/register_remaining.h"
#include "parallel/run_report.h"
#include "parallel/track_completion.h"
#include "parallel/wcds.h"
#include "retrieval/gps_pairs.h"
#include "retrieval/inverted_index.h"
#include "retrieval/kmeans.h"
#include "retrieval/pair_selection.h"
#include "retrieval/vocab_tree.h"
#include "synth/flight_plan.h"
#include "synth/model_compare.h"
#include "synth/render.h"
#include "synth/survey.h"
#include "synth/synthetic_block.h"
#include "synth/terrain.h"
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
                     MatchingOptions, StageRecord, ModelMetrics, RansacOptions, TriangulationOptions,
                     FlightPlanOptions, TerrainOptions, RenderOptions, SurveyOptions, SyntheticBlockOptions,
                     ModelCompareOptions, GeoreferenceOptions, AbsoluteBundleAdjustmentOptions,
                     GuidedMatchingOptions, OpenCvRobustOptions, TrackCompletionOptions, RegisterRemainingOptions,
                     MergeOptions, PipelineOptions>;
TYPED_TEST_SUITE(OptionFields, OptionTypes);

// The member count of the structs with a constructor (not aggregates, so MemberCount cannot
// count them): update with the struct.
size_t NumMembers(const GeoreferenceOptions*) { return 16; }
size_t NumMembers(const AbsoluteBundleAdjustmentOptions*) {  // its base's members, none of its own
  static_assert(sizeof(AbsoluteBundleAdjustmentOptions) == sizeof(BundleAdjustmentOptions));
  return MemberCount<BundleAdjustmentOptions>();
}
// camera_priors is run data (the pipeline fills it from the database), not in the field list.
size_t NumMembers(const MergeOptions*) {
  static_assert(std::is_same_v<decltype(MergeOptions::camera_priors), std::map<camera_t, Camera>>);
  return MemberCount<MergeOptions>() - 1;
}
template <typename T>
size_t NumMembers(const T*) {
  return MemberCount<T>();
}

TYPED_TEST(OptionFields, ListNamesEveryMember) {
  EXPECT_EQ(NumListedFields(TypeParam{}), NumMembers(static_cast<const TypeParam*>(nullptr)));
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

// The nested options of the merge and pipeline lists are objects of their own lists; the mode
// enum is its integer and is range-checked; camera_priors has no key.
TEST(OptionFields, MergeAndPipelineJson) {
  EXPECT_EQ(MemberCount<MergeOptions>(), 13u);
  const nlohmann::json merge = FieldToJson(MergeOptions{});
  EXPECT_FALSE(merge.contains("camera_priors"));
  EXPECT_EQ(merge.at("register_remaining").at("mapper").size(), FieldToJson(IncrementalMapperOptions{}).size());
  EXPECT_EQ(merge.at("track_completion").at("cross_model_pairs_only"), true);
  EXPECT_EQ(merge.at("alignment").at("max_error_px"), 1.8);
  const nlohmann::json pipeline = FieldToJson(PipelineOptions{});
  EXPECT_EQ(pipeline.at("mode"), 0);
  EXPECT_EQ(pipeline.at("merge"), merge);
  EXPECT_EQ(LeafNames<PipelineOptions>().front(), "image_dir");
  PipelineOptions back;
  FieldFromJson(nlohmann::json::parse(R"({"mode": 1})"), "pipeline", &back);
  EXPECT_EQ(back.mode, ReconstructMode::kIncremental);
  EXPECT_THROW(FieldFromJson(nlohmann::json::parse(R"({"mode": 2})"), "pipeline", &back), InputError);
  EXPECT_THROW(FieldFromJson(nlohmann::json::parse(R"({"merge": {"track_completion": 1}})"), "pipeline", &back),
               InputError);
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
  EXPECT_EQ(keys, (std::vector<std::string>{"cpu_s", "name", "peak_memory_bytes", "peak_memory_mb", "skipped",
                                            "summary", "time_s"}));
  ModelMetrics m = NonDefault<ModelMetrics>();
  const nlohmann::json j = MetricsToJson(m);
  EXPECT_EQ(j.size(), 8u);
  EXPECT_DOUBLE_EQ(j.at("registered_ratio").get<double>(), double(m.num_registered) / m.num_images);
  ModelMetrics back;
  FieldFromJson(j, "table2", &back);
  EXPECT_EQ(DifferingFields(back, m), std::vector<std::string>{});
}

// The constructors' defaults stay (the field list of the derived AbsoluteBundleAdjustmentOptions
// is its base's), and an Eigen vector is an array of its coefficients.
TEST(OptionFields, ConstructorDefaultsAndVectorsInJson) {
  const nlohmann::json j = FieldToJson(GeoreferenceOptions{});
  EXPECT_EQ(j.at("gps_ransac").at("max_error"), 10.0);
  EXPECT_EQ(j.at("triangulation").at("min_angle_deg"), 1.0);
  EXPECT_EQ(j.at("ba").at("max_iterations"), 100);
  EXPECT_EQ(j.at("ba").size(), FieldToJson(BundleAdjustmentOptions{}).size());
  EXPECT_EQ(FieldToJson(SurveyOptions{}).at("geo_offset"), nlohmann::json::parse("[500000.0, 5400000.0, 300.0]"));
  RenderOptions render;
  EXPECT_THROW(FieldFromJson(nlohmann::json::parse(R"({"sky_rgb": [1, 2]})"), "render", &render), InputError);
}

// Report files: every reported field of MapperStats (stats.json) and MergeReport (report.json's
// "merge") survives the JSON with a non-default value, and the files keep their keys.
std::vector<std::string> FlatKeys(const nlohmann::json& j, const std::string& prefix = "") {
  std::vector<std::string> keys;
  for (const auto& [key, value] : j.items()) {
    const std::string path = prefix + key;
    const nlohmann::json& inner = value.is_array() && !value.empty() ? value.front() : value;
    if (inner.is_object() && !inner.empty()) {
      for (const std::string& k : FlatKeys(inner, path + "/")) keys.push_back(k);
    } else {
      keys.push_back(path);
    }
  }
  return keys;
}

TEST(OptionFields, MapperStatsReportKeysRoundTrip) {
  MapperStats changed;
  ChangeReported(&changed);
  EXPECT_EQ(DifferingFields(changed, MapperStats{}), LeafNames<MapperStats>());  // every member is reported
  const nlohmann::json j = ReportToJson(changed);
  EXPECT_EQ(FlatKeys(j), (std::vector<std::string>{
                             "num_global_ba", "num_global_ba_iterations", "num_initial_pair_trials", "num_local_ba",
                             "num_local_ba_iterations", "num_observations_filtered", "num_points_merged",
                             "num_registration_failures", "time_s/global_ba", "time_s/local_ba",
                             "time_s/mapper_total", "time_s/registration", "time_s/triangulation"}));
  EXPECT_EQ(j.at("num_observations_filtered"), changed.num_points_filtered);
  MapperStats back;
  ReportFromJson(nlohmann::json::parse(j.dump()), "stats", &back);
  EXPECT_EQ(DifferingFields(back, changed), std::vector<std::string>{});
}

TEST(OptionFields, MergeReportKeysRoundTrip) {
  MergeReport changed;
  ChangeReported(&changed);
  ASSERT_EQ(changed.merges.size(), 1u);
  ASSERT_EQ(changed.unmerged_details.size(), 1u);
  EXPECT_TRUE(DifferingReported(changed, MergeReport{}).size() > 40);
  const nlohmann::json j = MergeReportToJson(changed);
  EXPECT_EQ(
      FlatKeys(j),
      (std::vector<std::string>{
          "common_point_queries", "failed_attempts", "final_ba/covisibility", "final_ba/dense_library", "final_ba/final_rmse_px",
          "final_ba/initial_rmse_px", "final_ba/iterations", "final_ba/solver", "final_ba/success", "final_ba/time_s", "final_filter/applied", "final_filter/ba_final_rmse_px",
          "final_filter/ba_iterations", "final_filter/ba_solved_again", "final_filter/ba_time_s",
          "final_filter/mean_error_before_px", "final_filter/median_error_px", "final_filter/observations",
          "final_filter/removed", "final_filter/sigma_px", "final_filter/studentized_median_error_px",
          "final_filter/threshold_px",
          "match_source_io/bytes_read", "match_source_io/cache_hits", "match_source_io/index_bytes",
          "match_source_io/index_rows", "match_source_io/max_rows_per_query", "match_source_io/peak_cache_bytes",
          "match_source_io/queries", "match_source_io/rows_read", "matches_loaded", "merges/cluster",
          "merges/common_points", "merges/fused_points", "merges/inliers", "merges/new_images", "merges/new_points",
          "merges/rms_error_px", "merges/round", "merges/scale", "message", "peak_memory_bytes",
          "principal_point/refined", "principal_point/trial/images", "principal_point/trial/iterations",
          "principal_point/trial/kept", "principal_point/trial/reason", "principal_point/trial/rmse_after_px",
          "principal_point/trial/rmse_before_px", "principal_point/trial/tried",
          "query_io/bytes_read", "query_io/max_bytes_per_query", "query_io/max_rows_per_query", "query_io/rows_read",
          "resected_images", "resection_new_points", "retry_rounds", "success", "time_alignment_s",
          "time_common_points_s", "time_s", "track_completion/continued_observations",
          "track_completion/created_points", "track_completion/matches", "track_completion/merged_points",
          "track_completion/pairs", "track_completion/points_after", "track_completion/points_before",
          "track_completion/time_s", "unmerged/_changed", "unmerged_details/_changed/common_points",
          "unmerged_details/_changed/inlier_rms_error_px", "unmerged_details/_changed/loose_inliers",
          "unmerged_details/_changed/loose_median_error_px", "unmerged_details/_changed/loose_threshold_px",
          "unmerged_details/_changed/median_error_px", "unmerged_details/_changed/one_to_one_common_points",
          "unmerged_details/_changed/reason", "unmerged_details/_changed/scale",
          "unmerged_details/_changed/similarity_inliers"}));
  EXPECT_EQ(j.at("merges").at(0).at("scale"), changed.merges[0].ref_from_source.scale);
  EXPECT_EQ(j.at("resected_images"), nlohmann::json(changed.register_remaining.registered));
  const MergeReport back = MergeReportFromJson(nlohmann::json::parse(j.dump()));
  EXPECT_EQ(DifferingReported(back, changed), std::vector<std::string>{});
  EXPECT_EQ(MergeReportToJson(back).dump(), j.dump());
  // An empty report keeps its empty array and objects.
  const nlohmann::json empty = MergeReportToJson(MergeReport{});
  EXPECT_TRUE(empty.at("merges").is_array());
  EXPECT_TRUE(empty.at("unmerged").is_object());
  EXPECT_TRUE(empty.at("resected_images").is_array());
  EXPECT_THROW(MergeReportFromJson(nlohmann::json::parse(R"({"merges": {}})")), InputError);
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
      {CheckMessage<GeoreferenceOptions>([](GeoreferenceOptions* o) { o->gcp_sigma_m = 0; }),
       "GeoreferenceOptions.gcp_sigma_m"},
      {CheckMessage<GeoreferenceOptions>([](GeoreferenceOptions* o) { o->gcp_image_long_side_px = -1; }),
       "GeoreferenceOptions.gcp_image_long_side_px"},
      {CheckMessage<GeoreferenceOptions>([](GeoreferenceOptions* o) { o->gps_ransac.max_error = 0; }),
       "RansacOptions.max_error"},
      {CheckMessage<SurveyOptions>([](SurveyOptions* o) { o->jpeg_quality = 0; }), "SurveyOptions.jpeg_quality"},
      {CheckMessage<SyntheticBlockOptions>([](SyntheticBlockOptions* o) { o->noise_px = -1; }),
       "SyntheticBlockOptions.noise_px"},
      {CheckMessage<GuidedMatchingOptions>([](GuidedMatchingOptions* o) { o->max_ratio = 2; }),
       "GuidedMatchingOptions.max_ratio"},
      {CheckMessage<MergeOptions>([](MergeOptions* o) { o->alignment.min_inliers = 0; }), "AlignmentOptions.min_inliers"},
      {CheckMessage<ModelCompareOptions>([](ModelCompareOptions* o) { o->max_alignment_error_gsd = 0; }),
       "ModelCompareOptions.max_alignment_error_gsd"},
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
