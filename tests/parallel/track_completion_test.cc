// Cross-cluster track completion on a 4 x 3 grid split into two halves that share no image:
// every ground point seen by both halves is one true track across the boundary.
#include "parallel/track_completion.h"

#include <algorithm>
#include <map>
#include <set>

#include <gtest/gtest.h>

#include "parallel/merging.h"
#include "testing/parallel_scene.h"

namespace psfm {
namespace {

using testing::MakeParallelScene;
using testing::SubModel;

const std::vector<image_t> kLeft = {1, 2, 5, 6, 9, 10}, kRight = {3, 4, 7, 8, 11, 12};

std::map<image_t, std::set<int>> Halves() {
  std::map<image_t, std::set<int>> models_of;
  for (image_t id : kLeft) models_of[id] = {0};
  for (image_t id : kRight) models_of[id] = {1};
  return models_of;
}

// How the model's points cover the true tracks (keypoint k of an image observes the true point
// gt.images[i].points2D[k].point3D_id).
struct TrackAudit {
  size_t duplicated_tracks = 0;  // true points whose observations sit in > 1 model point
  size_t mixed_points = 0;       // model points with observations of > 1 true point
  size_t cross_tracks = 0;       // true points seen by both halves (>= 1 image each)
  size_t joined_cross_tracks = 0;  // ... observed in both halves by one model point
};

TrackAudit Audit(const Reconstruction& model, const Reconstruction& gt) {
  TrackAudit audit;
  std::map<point3D_t, std::set<point3D_t>> model_points_of;
  const std::set<image_t> left(kLeft.begin(), kLeft.end());
  for (const auto& [id, point] : model.points3D) {
    std::set<point3D_t> truth;
    bool in_left = false, in_right = false;
    for (const TrackElement& el : point.track) {
      truth.insert(gt.images.at(el.image_id).points2D[el.point2D_idx].point3D_id);
      (left.count(el.image_id) ? in_left : in_right) = true;
    }
    if (truth.size() > 1) ++audit.mixed_points;
    for (point3D_t t : truth) model_points_of[t].insert(id);
    if (truth.size() == 1 && in_left && in_right) ++audit.joined_cross_tracks;
  }
  for (const auto& [t, ids] : model_points_of) audit.duplicated_tracks += ids.size() > 1;
  for (const auto& [id, point] : gt.points3D) {
    bool in_left = false, in_right = false;
    for (const TrackElement& el : point.track) (left.count(el.image_id) ? in_left : in_right) = true;
    audit.cross_tracks += in_left && in_right;
  }
  return audit;
}

// Deletes every model point observing the first `n` true tracks that cross the halves.
void DeleteCrossTracks(const Reconstruction& gt, size_t n, Reconstruction* model) {
  const std::set<image_t> left(kLeft.begin(), kLeft.end());
  for (point3D_t id : SortedPointIds(gt)) {
    if (n == 0) return;
    const std::vector<TrackElement>& track = gt.points3D.at(id).track;
    const size_t num_left = std::count_if(track.begin(), track.end(), [&](const TrackElement& el) {
      return left.count(el.image_id) > 0;
    });
    if (num_left == 0 || num_left == track.size()) continue;
    for (const TrackElement& el : track) {
      const point3D_t pid = model->images.at(el.image_id).points2D[el.point2D_idx].point3D_id;
      if (pid != kInvalidPoint3DId) DeletePoint3D(model, pid);
    }
    --n;
  }
}

TEST(CompleteCrossModelTracks, JoinsDuplicatesAndTriangulatesTheBoundary) {
  const testing::ParallelScene scene = MakeParallelScene({});
  // The two halves fused without common points: every cross track is two points; 30 cross
  // tracks are not triangulated at all (as if both clusters had missed them).
  Reconstruction merged = SubModel(scene.ground_truth, kLeft);
  FuseModel(SubModel(scene.ground_truth, kRight), Sim3d(), {}, &merged);
  DeleteCrossTracks(scene.ground_truth, 30, &merged);
  const TrackAudit before = Audit(merged, scene.ground_truth);
  EXPECT_GT(before.duplicated_tracks, 100u);
  EXPECT_EQ(before.joined_cross_tracks, 0u);

  const InMemoryMatchSource matches(scene.input);
  const TrackCompletionReport report =
      CompleteCrossModelTracks(matches, Halves(), TrackCompletionOptions(), IncrementalMapperOptions(), &merged);
  const TrackAudit after = Audit(merged, scene.ground_truth);
  std::printf("cross tracks %zu: duplicated %zu -> %zu, joined %zu -> %zu; %zu merged, %zu created, %zu pairs\n",
              after.cross_tracks, before.duplicated_tracks, after.duplicated_tracks, before.joined_cross_tracks,
              after.joined_cross_tracks, report.num_merged, report.num_created, report.num_pairs);
  EXPECT_EQ(after.duplicated_tracks, 0u);
  EXPECT_EQ(after.mixed_points, 0u);
  EXPECT_EQ(after.joined_cross_tracks, after.cross_tracks);  // every cross track is one point
  EXPECT_EQ(report.num_merged, before.duplicated_tracks);
  EXPECT_GE(report.num_created, 30u);  // the tracks no half triangulated
  EXPECT_EQ(report.num_points_after, merged.points3D.size());
  // Only the boundary pairs were loaded: no pair inside a half.
  EXPECT_LT(report.num_pairs, scene.input.pairs.size());
  EXPECT_LT(UpdateReprojectionErrors(&merged), 1e-6);
}

TEST(CompleteCrossModelTracks, DisabledOrOneModelChangesNothing) {
  const testing::ParallelScene scene = MakeParallelScene({});
  const InMemoryMatchSource matches(scene.input);
  Reconstruction merged = SubModel(scene.ground_truth, kLeft);
  const size_t num_points = merged.points3D.size();
  TrackCompletionOptions off;
  off.enabled = false;
  EXPECT_EQ(CompleteCrossModelTracks(matches, Halves(), off, {}, &merged).num_pairs, 0u);
  // All images in one model: no cross pair, nothing to do.
  std::map<image_t, std::set<int>> one;
  for (image_t id : kLeft) one[id] = {0};
  EXPECT_EQ(CompleteCrossModelTracks(matches, one, {}, {}, &merged).num_pairs, 0u);
  EXPECT_EQ(merged.points3D.size(), num_points);
}

TEST(MergeClusters, CompletesTracksAcrossTheMergedClusters) {
  const testing::ParallelScene scene = MakeParallelScene({});
  const InMemoryMatchSource matches(scene.input);
  MergeOptions options;
  options.final_bundle_adjustment = false;
  Reconstruction with, without;
  const MergeReport on = MergeClusters(matches, SubModel(scene.ground_truth, kLeft),
                                       {{"right", SubModel(scene.ground_truth, kRight)}},
                                       RegisteredImageIds(scene.ground_truth), {}, options, &with);
  options.track_completion.enabled = false;
  MergeClusters(matches, SubModel(scene.ground_truth, kLeft), {{"right", SubModel(scene.ground_truth, kRight)}},
                RegisteredImageIds(scene.ground_truth), {}, options, &without);
  const TrackAudit a = Audit(with, scene.ground_truth), b = Audit(without, scene.ground_truth);
  std::printf("merge: joined cross tracks %zu without, %zu with completion (of %zu); duplicated %zu / %zu\n",
              b.joined_cross_tracks, a.joined_cross_tracks, a.cross_tracks, b.duplicated_tracks, a.duplicated_tracks);
  ASSERT_EQ(on.merges.size(), 1u);
  EXPECT_GT(on.track_completion.num_pairs, 0u);
  EXPECT_EQ(a.duplicated_tracks, 0u);
  EXPECT_EQ(a.joined_cross_tracks, a.cross_tracks);
  EXPECT_LT(b.joined_cross_tracks, b.cross_tracks);
}

}  // namespace
}  // namespace psfm
