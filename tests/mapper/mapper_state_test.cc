#include "mapper/mapper_state.h"

#include <cmath>

#include <gtest/gtest.h>

#include "scene/correspondence_graph.h"

namespace psfm {
namespace {

// Three images of one pinhole camera (no distortion). Matches: (1,0)-(2,0), (2,0)-(3,1),
// (1,1)-(3,0). Feature (1,2) has no correspondence.
MapperInput HandMadeInput() {
  MapperInput input;
  input.cameras[1] = Camera::Pinhole(1, 100, 80, 50, 50, 49.5, 39.5);
  for (image_t id = 1; id <= 3; ++id)
    input.images[id] = MapperImage{id, 1, "i" + std::to_string(id), {{49.5, 39.5}, {10, 10}, {90, 70}}};
  input.pairs.push_back(MapperPair{1, 2, {{0, 0}}});
  input.pairs.push_back(MapperPair{1, 3, {{1, 0}}});
  input.pairs.push_back(MapperPair{2, 3, {{0, 1}}});
  return input;
}

struct HandMadeState {
  MapperInput input = HandMadeInput();
  CorrespondenceGraph graph{input};
  MapperState s = MakeMapperState(input, graph, {}, ComputeNormalizedFeatures(input, graph, 1));
  int TriCorrs(image_t image_id, point2D_t idx) const { return s.num_tri_corrs[graph.FeatureIndex(image_id, idx)]; }
  int Visible(image_t image_id) const { return s.num_visible[graph.ImageIndex(image_id)]; }
};

TEST(MakeMapperState, StartsEmpty) {
  HandMadeState h;
  EXPECT_EQ(h.s.num_registered, 0u);
  EXPECT_EQ(h.s.rec.images.size(), 3u);
  EXPECT_TRUE(h.s.rec.points3D.empty());
  ASSERT_EQ(h.s.normalized.size(), 9u);
  for (image_t id = 1; id <= 3; ++id) {
    EXPECT_FALSE(h.s.rec.images.at(id).registered);
    EXPECT_EQ(h.s.rec.images.at(id).points2D.size(), 3u);
    EXPECT_EQ(h.Visible(id), 0);
  }
  // Normalized coordinates: (x - cx) / fx with the principal point at 49.5, 39.5.
  EXPECT_DOUBLE_EQ(Normalized(h.s, 2, 0).x(), 0.0);
  EXPECT_DOUBLE_EQ(Normalized(h.s, 2, 1).x(), (10 - 49.5) / 50);
  EXPECT_DOUBLE_EQ(Normalized(h.s, 2, 2).y(), (70 - 39.5) / 50);
  EXPECT_EQ(h.s.used, std::vector<char>(3, 0));
}

TEST(MapperState, CountersFollowObservations) {
  HandMadeState h;
  RegisterImagePose(&h.s, 1, Rigid3d());
  RegisterImagePose(&h.s, 2, Rigid3d());
  EXPECT_EQ(h.s.num_registered, 2u);
  const point3D_t p = AddPointWithTrack(&h.s, {0, 0, 10}, {TrackElement{1, 0}, TrackElement{2, 0}});
  // (1,0) and (2,0) see each other; (2,0) is also matched to (3,1).
  EXPECT_EQ(h.TriCorrs(1, 0), 1);
  EXPECT_EQ(h.TriCorrs(2, 0), 1);
  EXPECT_EQ(h.TriCorrs(3, 1), 1);
  EXPECT_EQ(h.TriCorrs(3, 0), 0);
  EXPECT_EQ(h.Visible(1), 1);
  EXPECT_EQ(h.Visible(2), 1);
  EXPECT_EQ(h.Visible(3), 1);

  RegisterImagePose(&h.s, 3, Rigid3d());
  AddPointObservation(&h.s, p, TrackElement{3, 1});
  EXPECT_EQ(h.s.rec.points3D.at(p).track.size(), 3u);
  EXPECT_EQ(h.TriCorrs(2, 0), 2);  // (1,0) and (3,1) both have the point now
  EXPECT_TRUE(TrackHasImage(h.s.rec.points3D.at(p), 3));

  // Removing one of three observations keeps the point; removing another deletes it.
  DeletePointObservation(&h.s, 3, 1);
  EXPECT_FALSE(TrackHasImage(h.s.rec.points3D.at(p), 3));
  EXPECT_EQ(h.TriCorrs(2, 0), 1);
  DeletePointObservation(&h.s, 1, 0);
  EXPECT_TRUE(h.s.rec.points3D.empty());
  EXPECT_FALSE(h.s.rec.images.at(2).points2D[0].HasPoint3D());
  for (image_t id = 1; id <= 3; ++id) EXPECT_EQ(h.Visible(id), 0);
  for (size_t f = 0; f < h.s.num_tri_corrs.size(); ++f) EXPECT_EQ(h.s.num_tri_corrs[f], 0) << f;
}

TEST(MapperState, DeregisterRemovesObservationsAndPoints) {
  HandMadeState h;
  for (image_t id = 1; id <= 3; ++id) RegisterImagePose(&h.s, id, Rigid3d());
  const point3D_t p = AddPointWithTrack(&h.s, {0, 0, 10}, {TrackElement{1, 0}, TrackElement{2, 0}, TrackElement{3, 1}});
  const point3D_t q = AddPointWithTrack(&h.s, {1, 1, 10}, {TrackElement{1, 1}, TrackElement{3, 0}});
  DeregisterImage(&h.s, 3);
  EXPECT_EQ(h.s.num_registered, 2u);
  EXPECT_FALSE(h.s.rec.images.at(3).registered);
  EXPECT_EQ(h.s.rec.points3D.count(q), 0u);  // two-view point lost one of its views
  ASSERT_EQ(h.s.rec.points3D.count(p), 1u);
  EXPECT_EQ(h.s.rec.points3D.at(p).track.size(), 2u);
  EXPECT_EQ(h.TriCorrs(3, 1), 1);  // still matched to (2,0), which keeps the point
  EXPECT_EQ(h.TriCorrs(1, 1), 0);
  DeregisterImage(&h.s, 3);  // a second call is a no-op
  EXPECT_EQ(h.s.num_registered, 2u);
}

TEST(MapperState, MergePointsKeepsCounters) {
  HandMadeState h;
  for (image_t id = 1; id <= 3; ++id) RegisterImagePose(&h.s, id, Rigid3d());
  const point3D_t a = AddPointWithTrack(&h.s, {0, 0, 10}, {TrackElement{1, 0}, TrackElement{2, 0}});
  const point3D_t b = AddPointWithTrack(&h.s, {0, 0, 13}, {TrackElement{3, 1}});
  const std::vector<int> before = h.s.num_tri_corrs;
  EXPECT_EQ(MergePoints(&h.s, a, b), a);
  EXPECT_EQ(h.s.rec.points3D.size(), 1u);
  EXPECT_EQ(h.s.rec.points3D.at(a).track.size(), 3u);
  EXPECT_NEAR((h.s.rec.points3D.at(a).xyz - Eigen::Vector3d(0, 0, 11)).norm(), 0.0, 1e-12);  // track-weighted mean
  EXPECT_EQ(h.s.rec.images.at(3).points2D[1].point3D_id, a);
  EXPECT_EQ(h.s.num_tri_corrs, before);
}

TEST(ReprojectionErrorPx, ExactOnHandMadeCase) {
  HandMadeState h;
  RegisterImagePose(&h.s, 1, Rigid3d());
  // (0,0,10) projects to the principal point, where feature 0 lies.
  EXPECT_NEAR(ReprojectionErrorPx(h.s, 1, 0, {0, 0, 10}), 0.0, 1e-12);
  // (1,0,10): x = 49.5 + 50 * 0.1 = 54.5, five pixels from feature 0.
  EXPECT_NEAR(ReprojectionErrorPx(h.s, 1, 0, {1, 0, 10}), 5.0, 1e-12);
  EXPECT_TRUE(std::isinf(ReprojectionErrorPx(h.s, 1, 0, {0, 0, -10})));
}

TEST(MaxTriangulationAngleDeg, ExactOnHandMadeCase) {
  HandMadeState h;
  Rigid3d left, right, middle;
  left.translation = {1, 0, 0};    // centre (-1, 0, 0)
  right.translation = {-1, 0, 0};  // centre (1, 0, 0)
  middle.translation = {0, 0, 0};
  RegisterImagePose(&h.s, 1, left);
  RegisterImagePose(&h.s, 2, right);
  RegisterImagePose(&h.s, 3, middle);
  const point3D_t p = AddPointWithTrack(&h.s, {0, 0, 1}, {TrackElement{1, 0}, TrackElement{2, 0}, TrackElement{3, 1}});
  EXPECT_NEAR(MaxTriangulationAngleDeg(h.s, h.s.rec.points3D.at(p)), 90.0, 1e-9);
}

TEST(MakeMapperState, UsedImagesAreKept) {
  const MapperInput input = HandMadeInput();
  const CorrespondenceGraph graph(input);
  const MapperState s = MakeMapperState(input, graph, {0, 1}, ComputeNormalizedFeatures(input, graph, 2));
  EXPECT_EQ(s.used, (std::vector<char>{0, 1, 0}));  // padded to one entry per image
}

}  // namespace
}  // namespace psfm
