#include "scene/tracks.h"

#include <gtest/gtest.h>

#include "core/check.h"
#include "testing/scene_synthetic.h"

namespace psfm {
namespace {

MapperInput ThreeImages() {
  MapperInput input;
  input.cameras[1] = Camera::Pinhole(1, 100, 100, 100, 100, 50, 50);
  for (image_t id = 1; id <= 3; ++id) input.images[id] = MapperImage{id, 1, "", std::vector<Eigen::Vector2d>(4)};
  return input;
}

TEST(BuildTracks, ChainsMatchesIntoOneTrack) {
  MapperInput input = ThreeImages();
  input.pairs = {{1, 2, {{0, 1}}}, {2, 3, {{1, 2}}}, {1, 2, {{3, 3}}}};
  const FeatureTracks t = BuildTracks(input);
  ASSERT_EQ(t.tracks.size(), 2u);
  EXPECT_EQ(t.tracks[0], (std::vector<TrackElement>{{1, 0}, {2, 1}, {3, 2}}));
  EXPECT_EQ(t.tracks[1], (std::vector<TrackElement>{{1, 3}, {2, 3}}));
  EXPECT_EQ(t.num_conflicting_components, 0u);
}

TEST(BuildTracks, ConflictingImageFeaturesAreDropped) {
  MapperInput input = ThreeImages();
  // 1:0 - 2:0 - 3:0 - 1:1 puts two features of image 1 in one component.
  input.pairs = {{1, 2, {{0, 0}}}, {2, 3, {{0, 0}}}, {1, 3, {{1, 0}}}};
  const FeatureTracks t = BuildTracks(input);
  ASSERT_EQ(t.tracks.size(), 1u);
  EXPECT_EQ(t.tracks[0], (std::vector<TrackElement>{{2, 0}, {3, 0}}));
  EXPECT_EQ(t.num_conflicting_components, 1u);
  EXPECT_EQ(t.num_dropped_elements, 2u);
}

TEST(BuildTracks, ConflictLeavingOneElementDropsTrack) {
  MapperInput input = ThreeImages();
  input.pairs = {{1, 2, {{0, 0}, {1, 0}}}};
  const FeatureTracks t = BuildTracks(input);
  EXPECT_TRUE(t.tracks.empty());
  EXPECT_EQ(t.num_dropped_elements, 3u);
}

TEST(BuildTracks, BadIndexThrowsInputError) {
  MapperInput input = ThreeImages();
  input.pairs = {{1, 2, {{0, 9}}}};
  EXPECT_THROW(BuildTracks(input), InputError);
  input.pairs = {{1, 7, {{0, 0}}}};
  EXPECT_THROW(BuildTracks(input), InputError);
}

TEST(BuildTracks, RecoversTrueTracksWithoutOutliers) {
  testing::MapperSceneOptions o;
  o.num_points = 300;
  o.min_pair_matches = 1;
  const testing::MapperScene scene = testing::MakeMapperScene(o);
  const FeatureTracks t = BuildTracks(scene.input);
  EXPECT_EQ(t.tracks.size(), scene.truth.points3D.size());
  EXPECT_EQ(t.num_conflicting_components, 0u);
  for (const auto& track : t.tracks) {
    const point3D_t pid = scene.truth.images.at(track[0].image_id).points2D[track[0].point2D_idx].point3D_id;
    EXPECT_EQ(track.size(), scene.truth.points3D.at(pid).track.size());
  }
}

TEST(BuildTracks, DeterministicWithOutliers) {
  testing::MapperSceneOptions o;
  o.num_points = 300;
  o.outlier_ratio = 0.15;
  const testing::MapperScene scene = testing::MakeMapperScene(o);
  const FeatureTracks a = BuildTracks(scene.input), b = BuildTracks(scene.input);
  EXPECT_EQ(a.tracks, b.tracks);
  EXPECT_GT(a.num_conflicting_components, 0u);
  for (const auto& track : a.tracks)
    for (size_t k = 1; k < track.size(); ++k) EXPECT_LT(track[k - 1].image_id, track[k].image_id);
}

}  // namespace
}  // namespace psfm
