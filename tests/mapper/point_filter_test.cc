#include "mapper/point_filter.h"

#include <gtest/gtest.h>

#include "testing/scene_synthetic.h"

namespace psfm {
namespace {

TEST(FilterPoints, RemovesLargeReprojectionErrorsAndSmallAngles) {
  testing::MapperSceneOptions o;
  o.num_points = 200;
  const testing::MapperScene scene = testing::MakeMapperScene(o);
  const CorrespondenceGraph graph(scene.input);
  MapperState s = MakeMapperState(scene.input, graph, {}, ComputeNormalizedFeatures(scene.input, graph, 1));
  for (const auto& [id, image] : scene.truth.images) RegisterImagePose(&s, id, image.cam_from_world);
  // Three true points, one moved by 3 m (large errors everywhere), one with an observation
  // from another point (one bad observation).
  std::vector<point3D_t> ids;
  for (const auto& [id, p] : scene.truth.points3D) {
    if (p.track.size() < 4) continue;
    ids.push_back(AddPointWithTrack(&s, p.xyz, p.track));
    if (ids.size() == 3) break;
  }
  ASSERT_EQ(ids.size(), 3u);
  s.rec.points3D.at(ids[1]).xyz += Eigen::Vector3d(3, 0, 0);
  const size_t track2 = s.rec.points3D.at(ids[2]).track.size();
  const TrackElement moved = s.rec.points3D.at(ids[2]).track.back();
  s.rec.images.at(moved.image_id).points2D[moved.point2D_idx].xy += Eigen::Vector2d(30, 0);
  IncrementalMapperOptions options;
  const size_t removed = FilterAllPoints(options, &s);
  EXPECT_TRUE(s.rec.points3D.count(ids[0]));
  EXPECT_FALSE(s.rec.points3D.count(ids[1]));
  ASSERT_TRUE(s.rec.points3D.count(ids[2]));
  EXPECT_EQ(s.rec.points3D.at(ids[2]).track.size(), track2 - 1);
  EXPECT_GE(removed, 1u + 4u);
  // A point seen from (almost) one centre has no triangulation angle.
  options.filter_min_tri_angle_deg = 90;
  FilterAllPoints(options, &s);
  EXPECT_TRUE(s.rec.points3D.empty());
}

}  // namespace
}  // namespace psfm
