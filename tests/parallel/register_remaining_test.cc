#include "parallel/register_remaining.h"

#include <algorithm>

#include <gtest/gtest.h>

#include "core/check.h"
#include "testing/parallel_scene.h"

namespace psfm {
namespace {

using testing::MakeParallelScene;
using testing::MaxCenterDistance;
using testing::SubModel;

// 4 x 3 grid, ids row by row: column c holds images c+1, c+5, c+9.
testing::ParallelScene Scene(double spacing_m) {
  testing::ParallelSceneOptions options;
  options.spacing_m = spacing_m;
  return MakeParallelScene(options);
}

TEST(RegisterRemainingImages, ResectsAndTriangulatesExactly) {
  const testing::ParallelScene scene = Scene(20);
  Reconstruction rec = SubModel(scene.ground_truth, {1, 2, 3, 5, 6, 9, 10, 11});
  const InMemoryMatchSource matches(scene.input);
  const size_t points_before = rec.points3D.size(), observations_before = NumObservations(rec);
  const RegisterRemainingReport report = RegisterRemainingImages(matches, {4, 7, 8, 12, 99}, {}, &rec);
  // Every image of the block registers, at its true pose (exact observations).
  EXPECT_EQ(NumRegisteredImages(rec), 12u);
  EXPECT_EQ(report.registered.size(), 4u);
  EXPECT_LT(MaxCenterDistance(rec, scene.ground_truth), 1e-6);
  // The counters are the model's growth.
  EXPECT_EQ(rec.points3D.size(), points_before + report.num_new_points);
  EXPECT_GT(report.num_new_points, 0u);
  EXPECT_GT(report.num_new_observations, 100u);
  EXPECT_EQ(NumObservations(rec), observations_before + report.num_new_observations + 2 * report.num_new_points);
  // New points are at true ground positions: their reprojection error is ~0.
  EXPECT_LT(UpdateReprojectionErrors(&rec), 1e-6);
  // The unknown image fails with its reason, and is not left in the model.
  ASSERT_EQ(report.failed.size(), 1u);
  EXPECT_NE(report.failed.at(99).find("unknown to the match source"), std::string::npos);
  EXPECT_EQ(rec.images.count(99), 0u);
}

// With 30 m spacing the last column (4, 8, 12) does not overlap the first (1, 5, 9): from a
// model of the first column alone, those images can be resected only after images between
// them registered, i.e. on a second pass (they come first in the candidate list).
TEST(RegisterRemainingImages, LaterPassesUseImagesRegisteredEarlier) {
  const testing::ParallelScene scene = Scene(30);
  const InMemoryMatchSource matches(scene.input);
  const std::vector<image_t> candidates = {4, 8, 12, 3, 7, 11, 2, 6, 10};
  const Reconstruction start = SubModel(scene.ground_truth, {1, 5, 9});

  Reconstruction one_pass = start;
  RegisterRemainingOptions options;
  options.max_passes = 1;
  const RegisterRemainingReport first = RegisterRemainingImages(matches, candidates, options, &one_pass);
  EXPECT_GE(first.registered.size(), 3u);
  for (image_t id : {4u, 8u, 12u}) {
    EXPECT_EQ(std::count(first.registered.begin(), first.registered.end(), id), 0) << id;
    ASSERT_TRUE(first.failed.count(id)) << id;
    EXPECT_NE(first.failed.at(id).find("resection"), std::string::npos) << first.failed.at(id);
    EXPECT_EQ(one_pass.images.count(id), 0u) << id;  // no unregistered shell left in the model
  }

  Reconstruction more = start;
  options.max_passes = 3;
  const RegisterRemainingReport all = RegisterRemainingImages(matches, candidates, options, &more);
  EXPECT_TRUE(all.failed.empty());
  ASSERT_EQ(all.registered.size(), 9u);
  // The first pass is the same; the last column follows in later passes.
  EXPECT_EQ(std::vector<image_t>(all.registered.begin(), all.registered.begin() + first.registered.size()),
            first.registered);
  EXPECT_EQ(NumRegisteredImages(more), 12u);
  EXPECT_LT(MaxCenterDistance(more, scene.ground_truth), 1e-6);
}

TEST(RegisterRemainingImages, TooFewCorrespondencesIsReported) {
  const testing::ParallelScene scene = Scene(20);
  Reconstruction rec = SubModel(scene.ground_truth, {1, 2, 5, 6, 9, 10});
  const InMemoryMatchSource matches(scene.input);
  RegisterRemainingOptions options;
  options.mapper.abs_pose_min_num_inliers = 100000;
  const RegisterRemainingReport report = RegisterRemainingImages(matches, {3}, options, &rec);
  EXPECT_TRUE(report.registered.empty());
  ASSERT_EQ(report.failed.count(3), 1u);
  EXPECT_NE(report.failed.at(3).find("< 100000"), std::string::npos) << report.failed.at(3);
  EXPECT_EQ(NumRegisteredImages(rec), 6u);
}

TEST(RegisterRemainingOptions, CheckNamesTheField) {
  EXPECT_NO_THROW(RegisterRemainingOptions{}.Check());
  const std::pair<const char*, void (*)(RegisterRemainingOptions*)> bad[] = {
      {"abs_pose_min_num_inliers", [](RegisterRemainingOptions* o) { o->mapper.abs_pose_min_num_inliers = 2; }},
      {"abs_pose_max_error_px", [](RegisterRemainingOptions* o) { o->mapper.abs_pose_max_error_px = 0; }},
      {"tri_max_error_px", [](RegisterRemainingOptions* o) { o->mapper.tri_max_error_px = -1; }},
      {"filter_min_tri_angle_deg", [](RegisterRemainingOptions* o) { o->mapper.filter_min_tri_angle_deg = -1; }},
      {"max_passes", [](RegisterRemainingOptions* o) { o->max_passes = 0; }}};
  for (const auto& [field, set] : bad) {
    RegisterRemainingOptions o;
    set(&o);
    try {
      o.Check();
      ADD_FAILURE() << field;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace psfm
