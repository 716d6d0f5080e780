#include "parallel/merging.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/random.h"
#include "parallel/run_report.h"
#include "testing/parallel_scene.h"

namespace psfm {
namespace {

using testing::MakeParallelScene;
using testing::MaxCenterDistance;
using testing::SubModel;

Sim3d KnownSimilarity() {
  Sim3d t;  // new_from_gt
  t.scale = 2.5;
  t.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()));
  t.translation = Eigen::Vector3d(10, -4, 3);
  return t;
}

testing::ParallelScene Scene(double spacing_m = 20) {
  testing::ParallelSceneOptions options;
  options.spacing_m = spacing_m;
  return MakeParallelScene(options);
}

// The right half of a 4 x 3 grid, moved by a known similarity.
Reconstruction MovedRightHalf(const Reconstruction& gt) {
  Reconstruction right = SubModel(gt, {3, 4, 7, 8, 11, 12});
  TransformReconstruction(KnownSimilarity(), &right);
  return right;
}

MergeOptions FastOptions() {
  MergeOptions options;
  options.final_bundle_adjustment = false;
  return options;
}

TEST(AlignModels, RecoversKnownSimilarity) {
  const testing::ParallelScene scene = Scene();
  const Reconstruction left = SubModel(scene.ground_truth, {1, 2, 5, 6, 9, 10});
  const Reconstruction right = MovedRightHalf(scene.ground_truth);
  const InMemoryMatchSource matches(scene.input);
  const std::vector<CommonPoint> common = FindCommonPoints(matches, right, left);
  const AlignmentReport report = AlignModels(right, left, common, AlignmentOptions());
  ASSERT_TRUE(report.success) << report.message;
  const Sim3d expected = KnownSimilarity().Inverse();
  EXPECT_NEAR(report.ref_from_source.scale, expected.scale, 1e-3);
  EXPECT_LT(report.ref_from_source.rotation.angularDistance(expected.rotation), 1e-6);
  EXPECT_LT((report.ref_from_source.translation - expected.translation).norm(), 1e-4);
  EXPECT_EQ(report.num_inliers, common.size());
  EXPECT_LT(report.rms_error_px, 1e-4);
}

TEST(AlignModels, RejectsOutlierPoints) {
  const testing::ParallelScene scene = Scene();
  const Reconstruction left = SubModel(scene.ground_truth, {1, 2, 5, 6, 9, 10});
  Reconstruction right = MovedRightHalf(scene.ground_truth);
  int k = 0;  // move every fourth source point by 3 m (7.5 m after scaling)
  for (auto& [id, point] : right.points3D)
    if (k++ % 4 == 0) point.xyz += Eigen::Vector3d(7.5, 0, 0);
  const InMemoryMatchSource matches(scene.input);
  const std::vector<CommonPoint> common = FindCommonPoints(matches, right, left);
  const AlignmentReport report = AlignModels(right, left, common, AlignmentOptions());
  ASSERT_TRUE(report.success) << report.message;
  EXPECT_NEAR(report.ref_from_source.scale, 1 / 2.5, 1e-3);
  EXPECT_LT(report.num_inliers, common.size());
  EXPECT_GT(report.num_inliers, common.size() / 2);
}

TEST(AlignModels, TooFewCommonPointsFail) {
  const testing::ParallelScene scene = Scene();
  const Reconstruction left = SubModel(scene.ground_truth, {1, 2});
  const AlignmentReport report = AlignModels(left, left, {}, AlignmentOptions());
  EXPECT_FALSE(report.success);
  EXPECT_NE(report.message.find("common 3D points"), std::string::npos);
}

TEST(AlignModels, FailureRecordsCommonPointsInliersAndErrors) {
  // The source points are displaced by 0.4-0.8 m (several pixels at 40 m distance; cameras
  // unmoved): too far for the 1.8 px threshold, close enough for the 8x looser diagnosis.
  const testing::ParallelScene scene = Scene();
  const Reconstruction left = SubModel(scene.ground_truth, {1, 2, 5, 6, 9, 10});
  Reconstruction right = SubModel(scene.ground_truth, {3, 4, 7, 8, 11, 12});
  Rng rng = MakeRng(5);
  std::uniform_real_distribution<double> magnitude(0.4, 0.8);
  std::uniform_int_distribution<int> sign(0, 1);
  for (auto& [id, point] : right.points3D)
    for (int a = 0; a < 3; ++a) point.xyz[a] += (sign(rng) ? 1 : -1) * magnitude(rng);
  const InMemoryMatchSource matches(scene.input);
  const std::vector<CommonPoint> common = FindCommonPoints(matches, right, left);
  const AlignmentReport report = AlignModels(right, left, common, AlignmentOptions());
  ASSERT_FALSE(report.success);
  const AlignmentSummary& s = report.summary;
  std::printf("%zu common, %zu one-to-one, %zu inliers, median %.2f px; at %.1f px: %zu inliers, median %.2f px\n",
              s.num_common_points, s.num_unique_common_points, s.num_inliers, s.median_error_px,
              s.loose_threshold_px, s.num_loose_inliers, s.loose_median_error_px);
  EXPECT_EQ(s.num_common_points, common.size());
  EXPECT_GT(s.num_unique_common_points, 50u);
  EXPECT_LE(s.num_unique_common_points, s.num_common_points);
  EXPECT_LT(s.num_inliers, 12u);
  EXPECT_DOUBLE_EQ(s.loose_threshold_px, 8 * 1.8);
  EXPECT_GT(s.num_loose_inliers, s.num_unique_common_points / 2);
  EXPECT_GT(s.loose_median_error_px, 1.8);
  EXPECT_LT(s.loose_median_error_px, 14.4);
  EXPECT_EQ(s.message, report.message);
  EXPECT_NE(s.message.find("at 14.4 px: " + std::to_string(s.num_loose_inliers) + " inliers"), std::string::npos)
      << s.message;
}

TEST(MergeClusters, TwoHalvesRecoverGroundTruth) {
  const testing::ParallelScene scene = Scene();
  const Reconstruction left = SubModel(scene.ground_truth, {1, 2, 5, 6, 9, 10});
  const InMemoryMatchSource matches(scene.input);
  MergeOptions options;  // with the final BA
  Reconstruction merged;
  const MergeReport report = MergeClusters(matches, left, {{"right", MovedRightHalf(scene.ground_truth)}},
                                           RegisteredImageIds(scene.ground_truth), {}, options, &merged);
  ASSERT_TRUE(report.success);
  ASSERT_EQ(report.merges.size(), 1u);
  EXPECT_EQ(report.merges[0].name, "right");
  EXPECT_NEAR(report.merges[0].ref_from_source.scale, 1 / 2.5, 1e-3);
  EXPECT_EQ(report.merges[0].fuse.num_new_images, 6u);
  EXPECT_GT(report.merges[0].fuse.num_merged_points, 50u);
  EXPECT_TRUE(report.missing.empty());
  EXPECT_EQ(NumRegisteredImages(merged), 12u);
  EXPECT_LT(MaxCenterDistance(merged, scene.ground_truth), 1e-3);
  // Fused tracks: no ground point appears twice, so there are at most as many points as in the truth.
  EXPECT_LE(merged.points3D.size(), scene.ground_truth.points3D.size());
  EXPECT_LT(UpdateReprojectionErrors(&merged), 1e-3);
}

TEST(MergeClusters, MergesInOrderOfCommonPointsAndRetries) {
  // Spacing 30 m: column 4 does not overlap column 1, only column 3.
  const testing::ParallelScene scene = Scene(30);
  const Reconstruction first_column = SubModel(scene.ground_truth, {1, 5, 9});
  Reconstruction far = SubModel(scene.ground_truth, {4, 8, 12});
  TransformReconstruction(KnownSimilarity(), &far);
  const Reconstruction middle = SubModel(scene.ground_truth, {2, 3, 6, 7, 10, 11});
  const InMemoryMatchSource matches(scene.input);
  Reconstruction merged;
  const MergeReport report = MergeClusters(matches, first_column, {{"far", far}, {"middle", middle}},
                                           RegisteredImageIds(scene.ground_truth), {}, FastOptions(), &merged);
  ASSERT_EQ(report.merges.size(), 2u);
  EXPECT_EQ(report.merges[0].name, "middle");
  EXPECT_EQ(report.merges[1].name, "far");
  EXPECT_TRUE(report.unmerged.empty());
  EXPECT_EQ(NumRegisteredImages(merged), 12u);
  EXPECT_LT(MaxCenterDistance(merged, scene.ground_truth), 1e-3);
  EXPECT_GE(report.num_common_point_queries, 3u);
}

TEST(MergeClusters, UnmergeableClusterIsReportedWithItsImages) {
  const testing::ParallelScene scene = Scene();
  const Reconstruction left = SubModel(scene.ground_truth, {1, 2, 5, 6, 9, 10});
  const InMemoryMatchSource matches(scene.input);
  MergeOptions options = FastOptions();
  options.alignment.min_common_points = 1000000;
  options.resect_unregistered = false;
  Reconstruction merged;
  const MergeReport report = MergeClusters(matches, left, {{"right", MovedRightHalf(scene.ground_truth)}},
                                           RegisteredImageIds(scene.ground_truth), {}, options, &merged);
  EXPECT_TRUE(report.merges.empty());
  ASSERT_EQ(report.unmerged.count("right"), 1u);
  EXPECT_NE(report.unmerged.at("right").find("common 3D points"), std::string::npos);
  ASSERT_EQ(report.unmerged_details.count("right"), 1u);
  const AlignmentSummary& why = report.unmerged_details.at("right");
  EXPECT_GT(why.num_common_points, 50u);
  EXPECT_EQ(why.message, report.unmerged.at("right"));
  EXPECT_EQ(report.num_failed_attempts, 1u);
  const nlohmann::json j = MergeReportToJson(report);
  EXPECT_EQ(j.at("unmerged_details").at("right").at("common_points").get<size_t>(), why.num_common_points);
  EXPECT_EQ(j.at("unmerged_details").at("right").at("reason").get<std::string>(), why.message);
  EXPECT_EQ(report.missing.size(), 6u);
  EXPECT_NE(report.missing.at(3).find("right not merged"), std::string::npos);
  EXPECT_EQ(NumRegisteredImages(merged), 6u);
}

TEST(MergeClusters, ResectionRegistersMissingImages) {
  const testing::ParallelScene scene = Scene();
  const Reconstruction most = SubModel(scene.ground_truth, {1, 2, 3, 4, 5, 6, 8, 9, 10, 11, 12});
  const InMemoryMatchSource matches(scene.input);
  std::vector<image_t> expected = RegisteredImageIds(scene.ground_truth);
  expected.push_back(99);  // unknown to the match source
  Reconstruction merged;
  const MergeReport report = MergeClusters(matches, most, {}, expected, {{99, "no matches"}}, FastOptions(), &merged);
  ASSERT_EQ(report.register_remaining.registered.size(), 1u);
  EXPECT_EQ(report.register_remaining.registered[0], 7u);
  EXPECT_EQ(NumRegisteredImages(merged), 12u);
  EXPECT_LT(MaxCenterDistance(merged, scene.ground_truth), 1e-3);
  ASSERT_EQ(report.missing.size(), 1u);
  EXPECT_NE(report.missing.at(99).find("no matches"), std::string::npos);
  EXPECT_NE(report.missing.at(99).find("unknown"), std::string::npos);
}

TEST(MergeClusters, UnmergedClusterIsRetriedAfterResection) {
  // Spacing 30 m: column 4 shares no match with column 1 (M), so "far" cannot merge at first;
  // columns 2 and 3 (in no cluster model) are resected into M, after which "far" shares
  // images with M and merges in the retry round.
  const testing::ParallelScene scene = Scene(30);
  const Reconstruction first_column = SubModel(scene.ground_truth, {1, 5, 9});
  Reconstruction far = SubModel(scene.ground_truth, {4, 8, 12});
  TransformReconstruction(KnownSimilarity(), &far);
  const InMemoryMatchSource matches(scene.input);
  Reconstruction merged;
  const MergeReport report = MergeClusters(matches, first_column, {{"far", far}}, RegisteredImageIds(scene.ground_truth),
                                           {}, FastOptions(), &merged);
  EXPECT_EQ(report.num_retry_rounds, 1);
  ASSERT_EQ(report.merges.size(), 1u);
  EXPECT_EQ(report.merges[0].name, "far");
  EXPECT_EQ(report.merges[0].round, 1);
  EXPECT_TRUE(report.unmerged.empty());
  EXPECT_GE(report.num_failed_attempts, 1u);
  EXPECT_GE(report.register_remaining.registered.size(), 6u);
  EXPECT_EQ(NumRegisteredImages(merged), 12u);
  EXPECT_LT(MaxCenterDistance(merged, scene.ground_truth), 1e-3);

  // Without the retry the cluster stays unmerged, and its images are resected, not dropped.
  MergeOptions no_retry = FastOptions();
  no_retry.max_retry_rounds = 0;
  Reconstruction merged2;
  const MergeReport r2 = MergeClusters(matches, first_column, {{"far", far}}, RegisteredImageIds(scene.ground_truth),
                                       {}, no_retry, &merged2);
  EXPECT_EQ(r2.num_retry_rounds, 0);
  EXPECT_EQ(r2.unmerged.count("far"), 1u);
  EXPECT_EQ(r2.unmerged_details.at("far").num_common_points, 0u);
  EXPECT_EQ(NumRegisteredImages(merged2), 12u);
}

TEST(FilterObservations, RemovesLargeErrors) {
  const testing::ParallelScene scene = Scene();
  Reconstruction rec = SubModel(scene.ground_truth, {1, 2, 5});
  const size_t before = NumObservations(rec);
  rec.images[5].cam_from_world.translation += Eigen::Vector3d(5, 0, 0);  // image 5 wrong by many px
  const size_t removed = FilterObservations(4.0, &rec);
  EXPECT_GT(removed, 0u);
  EXPECT_LT(NumObservations(rec), before);
  EXPECT_EQ(FilterObservations(4.0, &rec), 0u);
}

// The scene with every track cut to exactly `length` observations (shorter points deleted).
Reconstruction WithTrackLength(const Reconstruction& rec, size_t length) {
  Reconstruction out = rec;
  for (point3D_t id : SortedPointIds(rec)) {
    const std::vector<TrackElement> track = out.points3D.at(id).track;
    if (track.size() < length) {
      DeletePoint3D(&out, id);
      continue;
    }
    for (size_t k = length; k < track.size(); ++k) DeleteObservation(&out, track[k].image_id, track[k].point2D_idx);
  }
  return out;
}

// Moves every tenth observation of `rec` by `far_px` and the others by `near_px` along x (axis 0)
// or y (1); returns the number moved by far_px.
size_t ShiftObservations(double far_px, double near_px, int axis, Reconstruction* rec) {
  size_t k = 0, num_far = 0;
  for (auto& [id, image] : rec->images)
    for (Point2D& p : image.points2D)
      if (p.HasPoint3D()) {
        const bool far = k++ % 10 == 0;
        p.xy[axis] += far ? far_px : near_px;
        num_far += far;
      }
  return num_far;
}

// Exact observations moved by hand on points seen 4 times: every tenth by 3 px, the others by
// 0.5 px. The median is 0.5 px; studentized by sqrt(1 - 3 / 8), 0.6325 px, so sigma = 0.6325 /
// 1.1774 = 0.5372 px and the 4-sigma threshold 2.149 px: exactly the 3 px observations go (none
// of the 0.5 px ones), and a 1.5 px floor does not change that.
TEST(FilterReprojectionNoise, RemovesTheTailBeyondFourSigmaOfTheMedianNoise) {
  const testing::ParallelScene scene = Scene();
  const Reconstruction four = WithTrackLength(scene.ground_truth, 4);
  ASSERT_GT(four.points3D.size(), 100u);
  for (const auto& [id, point] : four.points3D) ASSERT_EQ(point.track.size(), 4u);
  Reconstruction rec = four;
  const size_t num_far = ShiftObservations(3.0, 0.5, 0, &rec);
  const size_t num_near = NumObservations(rec) - num_far;
  const size_t before = NumObservations(rec);
  ASSERT_EQ(before, num_far + num_near);
  NoiseFilterReport r;
  FilterReprojectionNoise(4, 1.5, &rec, &r);
  EXPECT_TRUE(r.applied);
  EXPECT_EQ(r.num_observations, before);
  const double studentized = 0.5 / std::sqrt(1 - 3.0 / 8);
  EXPECT_NEAR(r.median_px, 0.5, 1e-6);
  EXPECT_NEAR(r.studentized_median_px, studentized, 1e-6);
  EXPECT_NEAR(r.sigma_px, studentized / 1.1774, 1e-6);
  EXPECT_NEAR(r.threshold_px, 4 * studentized / 1.1774, 1e-6);
  EXPECT_NEAR(r.mean_before_px, (3.0 * num_far + 0.5 * num_near) / before, 1e-6);
  EXPECT_EQ(r.num_removed, num_far);
  // Two-view points: studentized by sqrt(1/4), so 0.5 px reads as 1 px and sigma = 1 / 1.1774;
  // the 3 px observations (6 px studentized, 7 sigma) go. With the plain errors (session 14)
  // sigma would be half that.
  Reconstruction two = WithTrackLength(scene.ground_truth, 2);
  const size_t num_two_far = ShiftObservations(3.0, 0.5, 0, &two);
  NoiseFilterReport r2;
  FilterReprojectionNoise(4, 1.5, &two, &r2);
  EXPECT_NEAR(r2.median_px, 0.5, 1e-6);
  EXPECT_NEAR(r2.studentized_median_px, 1.0, 1e-6);
  EXPECT_NEAR(r2.sigma_px, 1 / 1.1774, 1e-6);
  EXPECT_NEAR(r2.threshold_px, 4 / 1.1774, 1e-6);
  EXPECT_EQ(r2.num_removed, num_two_far);
  // The floor holds for the plain error: with a 3.5 px floor nothing within it goes.
  Reconstruction two_again = WithTrackLength(scene.ground_truth, 2);
  ShiftObservations(3.0, 0.5, 0, &two_again);
  FilterReprojectionNoise(4, 3.5, &two_again, &r2);
  EXPECT_EQ(r2.num_removed, 0u);
  // Every 0.5 px observation of a point that kept two or more is still there.
  for (const auto& [id, point] : rec.points3D)
    for (const TrackElement& el : point.track) EXPECT_LT(ReprojectionError(rec, point, el), 0.5 + 1e-6);
  // The floor: 0.3 px and every tenth 2 px give 4 sigma = 4 x 0.3 / 0.7906 / 1.1774 = 1.289 px;
  // with a 1.5 px floor the 2 px observations go, with a 2.5 px floor none does.
  for (double floor_px : {1.5, 2.5}) {
    Reconstruction again = four;
    const size_t num_2px = ShiftObservations(2.0, 0.3, 1, &again);
    FilterReprojectionNoise(4, floor_px, &again, &r);
    EXPECT_NEAR(r.sigma_px, 0.3 / std::sqrt(1 - 3.0 / 8) / 1.1774, 1e-6);
    EXPECT_NEAR(r.threshold_px, floor_px, 1e-12);
    EXPECT_EQ(r.num_removed, floor_px < 2 ? num_2px : 0u);
  }
}

}  // namespace
}  // namespace psfm
