#include "mapper/registration.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "core/check.h"
#include "mapper/initial_pair.h"
#include "mapper/next_view_policy.h"
#include "mapper/spread_score.h"
#include "scene/correspondence_graph.h"
#include "testing/scene_synthetic.h"

namespace psfm {
namespace {

// A 6 x 1 nadir strip, 25 m spacing at 100 m (111 m footprint): image 1 and image 6 do not
// overlap. 15% outlier matches.
struct Fixture {
  testing::MapperScene scene = [] {
    testing::MapperSceneOptions o;
    o.grid_x = 6;
    o.grid_y = 1;
    o.spacing_m = 25;
    o.num_points = 3000;
    o.outlier_ratio = 0.15;
    o.seed = 11;
    return testing::MakeMapperScene(o);
  }();
  CorrespondenceGraph graph{scene.input};
  MapperState s = MakeMapperState(scene.input, graph, {}, ComputeNormalizedFeatures(scene.input, graph, 1));

  // Registers the images at their true poses and adds the true points seen by two or more of them.
  void SeedWithTruth(const std::vector<image_t>& ids) {
    const std::set<image_t> set(ids.begin(), ids.end());
    for (image_t id : ids) RegisterImagePose(&s, id, scene.truth.images.at(id).cam_from_world);
    for (const auto& [pid, point] : scene.truth.points3D) {
      std::vector<TrackElement> track;
      for (const TrackElement& el : point.track)
        if (set.count(el.image_id)) track.push_back(el);
      if (track.size() >= 2) AddPointWithTrack(&s, point.xyz, track);
    }
  }
  int Visible(image_t id) const { return s.num_visible[graph.ImageIndex(id)]; }
};

TEST(RegisterNextImage, RecoversTruePoseAndAddsOneObservationPerPoint) {
  Fixture f;
  f.SeedWithTruth({2, 3});
  const IncrementalMapperOptions options;
  const size_t points_before = f.s.rec.points3D.size();
  const RegistrationReport report = RegisterNextImage(4, options, &f.s);
  ASSERT_TRUE(report.success) << report.reason;
  EXPECT_TRUE(f.s.rec.images.at(4).registered);
  EXPECT_EQ(f.s.num_registered, 3u);
  EXPECT_GE(report.num_correspondences, report.num_inliers);
  EXPECT_GE(report.num_inliers, report.num_observations);
  EXPECT_GT(report.num_observations, 200u);
  EXPECT_EQ(f.s.rec.points3D.size(), points_before);  // registration adds observations, not points

  const Rigid3d& truth = f.scene.truth.images.at(4).cam_from_world;
  const Rigid3d& est = f.s.rec.images.at(4).cam_from_world;
  std::printf("registration: centre %.4f m, rotation %.4f deg\n", (ProjectionCenter(truth) - ProjectionCenter(est)).norm(),
              truth.rotation.angularDistance(est.rotation) * 180 / M_PI);
  // Measured 0.0148 m (GSD ~ 0.11 m) and 0.0082 deg; asserted within 3x.
  EXPECT_LT((ProjectionCenter(truth) - ProjectionCenter(est)).norm(), 0.044);
  EXPECT_LT(truth.rotation.angularDistance(est.rotation) * 180 / M_PI, 0.024);

  // Every new observation: one per point, within the threshold, and on the true point.
  size_t num_obs = 0, wrong = 0;
  std::set<point3D_t> seen;
  const Image& image = f.s.rec.images.at(4);
  for (point2D_t k = 0; k < image.points2D.size(); ++k) {
    const point3D_t pid = image.points2D[k].point3D_id;
    if (pid == kInvalidPoint3DId) continue;
    ++num_obs;
    EXPECT_TRUE(seen.insert(pid).second) << "point " << pid << " observed twice";
    EXPECT_LE(ReprojectionErrorPx(f.s, 4, k, f.s.rec.points3D.at(pid).xyz), options.abs_pose_max_error_px);
    const point3D_t true_pid = f.scene.truth.images.at(4).points2D[k].point3D_id;
    const TrackElement first = f.s.rec.points3D.at(pid).track.front();
    if (true_pid != f.scene.truth.images.at(first.image_id).points2D[first.point2D_idx].point3D_id) ++wrong;
  }
  EXPECT_EQ(num_obs, report.num_observations);
  EXPECT_EQ(wrong, 0u);
}

TEST(RegisterNextImage, FailureCountsTrialAndKeepsModel) {
  Fixture f;
  f.SeedWithTruth({1, 2});
  IncrementalMapperOptions options;
  // Image 6 sees no point of images 1 and 2 (only outlier matches can link them).
  const RegistrationReport far = RegisterNextImage(6, options, &f.s);
  EXPECT_FALSE(far.success);
  EXPECT_LT(static_cast<int>(far.num_correspondences), options.abs_pose_min_num_inliers);
  EXPECT_NE(far.reason.find("too few 2D-3D correspondences"), std::string::npos) << far.reason;
  EXPECT_FALSE(f.s.rec.images.at(6).registered);
  EXPECT_EQ(f.s.num_reg_trials[f.graph.ImageIndex(6)], 1);

  // Image 3 has correspondences but fewer than an inflated minimum.
  options.abs_pose_min_num_inliers = 100000;
  const size_t obs_before = NumObservations(f.s.rec);
  const RegistrationReport report = RegisterNextImage(3, options, &f.s);
  EXPECT_FALSE(report.success);
  EXPECT_GT(report.num_correspondences, 0u);
  EXPECT_EQ(f.s.num_registered, 2u);
  EXPECT_EQ(NumObservations(f.s.rec), obs_before);
  EXPECT_EQ(f.s.num_reg_trials[f.graph.ImageIndex(3)], 1);
  EXPECT_EQ(f.s.visible_at_last_failure[f.graph.ImageIndex(3)], f.Visible(3));
}

// The shared resection (also parallel/register_remaining): true 2D-3D correspondences of image
// 4, plus a second point for one feature and an unavailable one; one observation per feature
// and per point, unavailable ones never accepted.
TEST(ResectImage, OneObservationPerFeatureAndPointAvailableOnly) {
  Fixture f;
  const Image& truth = f.scene.truth.images.at(4);
  const Camera& camera = f.scene.truth.cameras.at(truth.camera_id);
  std::vector<Correspondence2D3D> corrs;
  for (point2D_t k = 0; k < truth.points2D.size(); ++k) {
    if (!truth.points2D[k].HasPoint3D()) continue;
    const Eigen::Vector3d& xyz = f.scene.truth.points3D.at(truth.points2D[k].point3D_id).xyz;
    corrs.push_back({k, truth.points2D[k].point3D_id, ImageToNormalized(camera, truth.points2D[k].xy), xyz, true});
  }
  ASSERT_GE(corrs.size(), 100u);
  Correspondence2D3D same_feature = corrs[1];  // feature of corrs[0], point of corrs[1]
  same_feature.idx = corrs[0].idx;
  corrs.push_back(same_feature);
  corrs[2].available = false;
  const ResectionResult r = ResectImage(corrs, camera, truth.points2D, IncrementalMapperOptions{}, 7);
  ASSERT_TRUE(r.success) << r.reason;
  EXPECT_LT((ProjectionCenter(r.cam_from_world) - ProjectionCenter(truth.cam_from_world)).norm(), 0.05);
  std::set<point2D_t> features;
  std::set<point3D_t> points;
  for (size_t k : r.accepted) {
    EXPECT_TRUE(features.insert(corrs[k].idx).second);
    EXPECT_TRUE(points.insert(corrs[k].point3D_id).second);
    EXPECT_NE(k, 2u);
  }
  EXPECT_EQ(r.accepted.size(), corrs.size() - 2);  // the duplicate feature and the unavailable one
  IncrementalMapperOptions strict;
  strict.abs_pose_min_num_inliers = static_cast<int>(corrs.size()) + 1;
  const ResectionResult few = ResectImage(corrs, camera, truth.points2D, strict, 7);
  EXPECT_FALSE(few.success);
  EXPECT_NE(few.reason.find("too few 2D-3D correspondences"), std::string::npos);
}

TEST(NextImageScore, VisiblePointsTimesSpread) {
  Fixture f;
  EXPECT_EQ(NextImageScore(f.s, 3), 0.0);  // nothing triangulated yet
  f.SeedWithTruth({2, 3});
  std::vector<Eigen::Vector2d> visible;
  const Image& image = f.s.rec.images.at(4);
  for (point2D_t k = 0; k < image.points2D.size(); ++k)
    if (f.s.num_tri_corrs[f.graph.FeatureIndex(4, k)] > 0) visible.push_back(image.points2D[k].xy);
  ASSERT_EQ(static_cast<int>(visible.size()), f.Visible(4));
  EXPECT_DOUBLE_EQ(NextImageScore(f.s, 4), visible.size() * SpreadScore(f.s.rec.cameras.at(1), visible, 6));
}

TEST(RankNextImages, BestFirstAndRetryPolicy) {
  Fixture f;
  f.SeedWithTruth({3, 4});
  IncrementalMapperOptions options;
  const std::vector<image_t> ranked = RankNextImages(f.s, options);
  // Registered images are not offered; image 1 and 6 see the middle pair, 2 and 5 more of it.
  for (image_t id : ranked) EXPECT_TRUE(id != 3 && id != 4);
  ASSERT_GE(ranked.size(), 2u);
  for (size_t k = 1; k < ranked.size(); ++k)
    EXPECT_GE(NextImageScore(f.s, ranked[k - 1]), NextImageScore(f.s, ranked[k]));
  EXPECT_TRUE((ranked[0] == 2 || ranked[0] == 5)) << ranked[0];

  // A failed image is skipped until its visible count grows by 20%.
  const size_t idx = f.graph.ImageIndex(ranked[0]);
  f.s.num_reg_trials[idx] = 1;
  f.s.visible_at_last_failure[idx] = f.Visible(ranked[0]);
  std::vector<image_t> after = RankNextImages(f.s, options);
  EXPECT_EQ(std::count(after.begin(), after.end(), ranked[0]), 0);
  f.s.visible_at_last_failure[idx] = static_cast<int>(f.Visible(ranked[0]) / 1.25);
  after = RankNextImages(f.s, options);
  EXPECT_EQ(std::count(after.begin(), after.end(), ranked[0]), 1);
  // ... and never again once it used up its trials.
  f.s.num_reg_trials[idx] = options.max_reg_trials;
  after = RankNextImages(f.s, options);
  EXPECT_EQ(std::count(after.begin(), after.end(), ranked[0]), 0);

  // Images with fewer visible points than the minimum are not candidates.
  options.min_num_visible_to_try = 1000000;
  EXPECT_TRUE(RankNextImages(f.s, options).empty());
}

// The policy is one option: "visible_count" ranks by visible points alone; unknown names fail Check().
TEST(RankNextImages, PolicyIsSelectable) {
  Fixture f;
  f.SeedWithTruth({3, 4});
  IncrementalMapperOptions options;
  options.next_view_policy = "visible_count";
  const std::vector<image_t> ranked = RankNextImages(f.s, options);
  ASSERT_GE(ranked.size(), 2u);
  for (size_t k = 1; k < ranked.size(); ++k) EXPECT_GE(f.Visible(ranked[k - 1]), f.Visible(ranked[k]));
  EXPECT_EQ(NextViewPolicyNames(), (std::vector<std::string>{"visible_x_spread", "visible_count"}));
  options.next_view_policy = "no_such_policy";
  EXPECT_THROW(options.Check(), InputError);
}

}  // namespace
}  // namespace psfm
