#include "mapper/initial_pair.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "scene/correspondence_graph.h"
#include "testing/scene_synthetic.h"

namespace psfm {
namespace {

double AngleDeg(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return a.angularDistance(b) * 180 / M_PI;
}
double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180 / M_PI;
}

// A 4 x 3 nadir grid (20 m spacing at 100 m: ~11 degree baselines, 30 m relief) with 15%
// outlier matches.
struct Fixture {
  testing::MapperScene scene = [] {
    testing::MapperSceneOptions o;
    o.outlier_ratio = 0.15;
    o.seed = 7;
    o.relief_m = 30;  // 10 m (near-planar) leaves ~0.4 deg of rotation-baseline ambiguity in two views
    return testing::MakeMapperScene(o);
  }();
  CorrespondenceGraph graph{scene.input};
  std::vector<Eigen::Vector2d> normalized = ComputeNormalizedFeatures(scene.input, graph, 1);
  MapperState s = MakeMapperState(scene.input, graph, {}, normalized);
  point3D_t TruePoint(image_t image_id, point2D_t idx) const {
    return scene.truth.images.at(image_id).points2D[idx].point3D_id;
  }
};

TEST(RankInitialPairs, RespectsLimitsTriedAndUsedImages) {
  Fixture f;
  IncrementalMapperOptions options;
  options.init_max_num_trials = 5;
  const auto pairs = RankInitialPairs(f.s, options, {});
  ASSERT_EQ(pairs.size(), 5u);
  for (const auto& [a, b] : pairs) {
    EXPECT_LT(a, b);
    EXPECT_GE(f.graph.NumCorrespondencesBetween(a, b), options.init_min_num_inliers);
  }
  EXPECT_EQ(RankInitialPairs(f.s, options, {}), pairs);  // deterministic

  // A tried pair is not offered again; the next candidates move up.
  const auto without_best = RankInitialPairs(f.s, options, {pairs[0]});
  ASSERT_FALSE(without_best.empty());
  EXPECT_EQ(without_best[0], pairs[1]);
  for (const auto& p : without_best) EXPECT_NE(p, pairs[0]);

  // Pairs with an image used by an earlier model are excluded.
  const image_t used_image = pairs[0].first;
  std::vector<char> used(f.graph.ImageIds().size(), 0);
  used[f.graph.ImageIndex(used_image)] = 1;
  const MapperState s2 = MakeMapperState(f.scene.input, f.graph, used, f.normalized);
  for (const auto& [a, b] : RankInitialPairs(s2, options, {})) {
    EXPECT_NE(a, used_image);
    EXPECT_NE(b, used_image);
  }

  // Nothing qualifies when the inlier minimum exceeds every pair.
  options.init_min_num_inliers = 1000000;
  EXPECT_TRUE(RankInitialPairs(f.s, options, {}).empty());
}

TEST(TryInitialPair, RecoversRelativePoseAndTriangulatesTrueTracks) {
  Fixture f;
  const IncrementalMapperOptions options;
  const auto pairs = RankInitialPairs(f.s, options, {});
  ASSERT_FALSE(pairs.empty());
  const auto [a, b] = pairs[0];
  ASSERT_TRUE(TryInitialPair(a, b, options, &f.s));
  EXPECT_EQ(f.s.num_registered, 2u);
  EXPECT_TRUE(f.s.rec.images.at(a).registered);
  EXPECT_TRUE(f.s.rec.images.at(b).registered);

  // Relative pose against the truth: rotation and baseline direction.
  const Rigid3d& ta = f.scene.truth.images.at(a).cam_from_world;
  const Rigid3d& tb = f.scene.truth.images.at(b).cam_from_world;
  const Eigen::Quaterniond true_rel = tb.rotation * ta.rotation.inverse();
  const Eigen::Vector3d true_t = tb.translation - true_rel * ta.translation;
  const Rigid3d& ea = f.s.rec.images.at(a).cam_from_world;
  const Rigid3d& eb = f.s.rec.images.at(b).cam_from_world;
  EXPECT_LT(AngleDeg(ea.rotation, Eigen::Quaterniond::Identity()), 1e-12);
  std::printf("initial pair: rotation %.4f deg, translation direction %.4f deg\n", AngleDeg(eb.rotation, true_rel),
              AngleDeg(eb.translation, true_t));
  // Measured 0.039 deg / 0.159 deg; asserted within 3x.
  EXPECT_LT(AngleDeg(eb.rotation, true_rel), 0.1);
  EXPECT_LT(AngleDeg(eb.translation, true_t), 0.47);

  // Points: most inlier matches triangulated, within the error bound, on true tracks only.
  const size_t num_matches = f.graph.FindMatchesBetween(a, b).size();
  ASSERT_GT(f.s.rec.points3D.size(), num_matches / 2);
  size_t wrong = 0;
  for (const auto& [id, point] : f.s.rec.points3D) {
    ASSERT_EQ(point.track.size(), 2u);
    for (const TrackElement& el : point.track)
      EXPECT_LE(ReprojectionErrorPx(f.s, el.image_id, el.point2D_idx, point.xyz), options.tri_max_error_px);
    const point3D_t t0 = f.TruePoint(point.track[0].image_id, point.track[0].point2D_idx);
    const point3D_t t1 = f.TruePoint(point.track[1].image_id, point.track[1].point2D_idx);
    if (t0 == kInvalidPoint3DId || t0 != t1) ++wrong;
  }
  EXPECT_LT(static_cast<double>(wrong) / f.s.rec.points3D.size(), 0.01);
}

TEST(TryInitialPair, FailureLeavesStateUnchanged) {
  Fixture f;
  IncrementalMapperOptions options;
  const auto pairs = RankInitialPairs(f.s, options, {});
  ASSERT_FALSE(pairs.empty());
  const auto [a, b] = pairs[0];
  // The pair's median triangulation angle (~11 degrees) is below a 45 degree minimum.
  options.init_min_tri_angle_deg = 45;
  EXPECT_FALSE(TryInitialPair(a, b, options, &f.s));
  // More inliers required than there are matches.
  options = IncrementalMapperOptions();
  options.init_min_num_inliers = static_cast<int>(f.graph.FindMatchesBetween(a, b).size()) + 1;
  EXPECT_FALSE(TryInitialPair(a, b, options, &f.s));
  EXPECT_EQ(f.s.num_registered, 0u);
  EXPECT_TRUE(f.s.rec.points3D.empty());
  EXPECT_FALSE(f.s.rec.images.at(a).registered);
  for (int n : f.s.num_tri_corrs) ASSERT_EQ(n, 0);
  // The same state still starts from the pair with default options.
  EXPECT_TRUE(TryInitialPair(a, b, IncrementalMapperOptions(), &f.s));
}

}  // namespace
}  // namespace psfm
