#include "scene/scene.h"

#include <cmath>

#include <gtest/gtest.h>

#include "core/check.h"

namespace psfm {
namespace {

// Two cameras 1 m apart looking down +z at points on z = 10, with exact observations.
Reconstruction MakeTwoViewScene() {
  Reconstruction rec;
  rec.cameras[1] = Camera::Pinhole(1, 640, 480, 500, 500, 320, 240);
  for (image_t id : {1u, 2u}) {
    Image im;
    im.image_id = id;
    im.camera_id = 1;
    im.name = "im" + std::to_string(id) + ".jpg";
    im.registered = true;
    im.cam_from_world.translation = Eigen::Vector3d(id == 1 ? 0.0 : -1.0, 0, 0);
    im.points2D.resize(3);
    rec.images[id] = im;
  }
  const Eigen::Vector3d pts[3] = {{0, 0, 10}, {1, 1, 10}, {-1, 0.5, 10}};
  for (int k = 0; k < 3; ++k) {
    for (image_t id : {1u, 2u}) {
      Image& im = rec.images[id];
      Eigen::Vector2d uv;
      ProjectToImage(rec.cameras[1], im.cam_from_world * pts[k], &uv);
      im.points2D[k].xy = uv;
    }
  }
  return rec;
}

TEST(Scene, AddPointLinksObservations) {
  Reconstruction rec = MakeTwoViewScene();
  const point3D_t id = AddPoint3D(&rec, {0, 0, 10}, {{1, 0}, {2, 0}});
  EXPECT_EQ(rec.images[1].points2D[0].point3D_id, id);
  EXPECT_EQ(rec.images[2].points2D[0].point3D_id, id);
  EXPECT_EQ(rec.images[1].NumPoints3D(), 1u);
  EXPECT_NEAR(ReprojectionError(rec, rec.points3D[id], {2, 0}), 0.0, 1e-9);
  // A point2D can observe only one 3D point.
  EXPECT_THROW(AddPoint3D(&rec, {0, 0, 10}, {{1, 0}, {2, 1}}), CheckError);
}

TEST(Scene, DeleteObservationRemovesShortTracks) {
  Reconstruction rec = MakeTwoViewScene();
  const point3D_t id = AddPoint3D(&rec, {0, 0, 10}, {{1, 0}, {2, 0}});
  EXPECT_TRUE(DeleteObservation(&rec, 1, 0));
  EXPECT_EQ(rec.points3D.count(id), 0u);
  EXPECT_FALSE(rec.images[2].points2D[0].HasPoint3D());
}

TEST(Scene, MergePointsUnionsTracksAndAveragesPosition) {
  Reconstruction rec = MakeTwoViewScene();
  const point3D_t a = AddPoint3D(&rec, {1, 1, 10}, {{1, 1}});
  const point3D_t b = AddPoint3D(&rec, {1, 1, 12}, {{2, 1}});
  EXPECT_EQ(MergePoints3D(&rec, a, b), a);
  EXPECT_EQ(rec.points3D.size(), 1u);
  EXPECT_EQ(rec.points3D[a].track.size(), 2u);
  EXPECT_NEAR(rec.points3D[a].xyz.z(), 11.0, 1e-12);
  EXPECT_EQ(rec.images[2].points2D[1].point3D_id, a);
}

TEST(Scene, ErrorsAndStatistics) {
  Reconstruction rec = MakeTwoViewScene();
  AddPoint3D(&rec, {0, 0, 10}, {{1, 0}, {2, 0}});
  AddPoint3D(&rec, {1, 1, 10}, {{1, 1}, {2, 1}});
  rec.images[2].points2D[1].xy += Eigen::Vector2d(3, 4);  // 5 px error on one observation
  EXPECT_NEAR(UpdateReprojectionErrors(&rec), 5.0 / 4.0, 1e-9);
  EXPECT_DOUBLE_EQ(MeanTrackLength(rec), 2.0);
  EXPECT_EQ(NumObservations(rec), 4u);
  EXPECT_EQ(NumRegisteredImages(rec), 2u);
  EXPECT_EQ(RegisteredImageIds(rec), (std::vector<image_t>{1, 2}));
}

TEST(Scene, SimilarityTransformPreservesReprojection) {
  Reconstruction rec = MakeTwoViewScene();
  const point3D_t id = AddPoint3D(&rec, {-1, 0.5, 10}, {{1, 2}, {2, 2}});
  Sim3d t;
  t.scale = 2.5;
  t.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()));
  t.translation = Eigen::Vector3d(10, -4, 3);
  const Eigen::Vector3d c2 = ProjectionCenter(rec.images[2].cam_from_world);
  TransformReconstruction(t, &rec);
  EXPECT_NEAR(ReprojectionError(rec, rec.points3D[id], {1, 2}), 0.0, 1e-9);
  EXPECT_NEAR(ReprojectionError(rec, rec.points3D[id], {2, 2}), 0.0, 1e-9);
  EXPECT_NEAR((ProjectionCenter(rec.images[2].cam_from_world) - t * c2).norm(), 0.0, 1e-9);
}

TEST(Rigid3d, InverseAndComposition) {
  Rigid3d a;
  a.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY()));
  a.translation = Eigen::Vector3d(1, 2, 3);
  const Eigen::Vector3d x(0.5, -2, 7);
  EXPECT_NEAR((a.Inverse() * (a * x) - x).norm(), 0.0, 1e-12);
  EXPECT_NEAR(((a * a.Inverse()) * x - x).norm(), 0.0, 1e-12);
  Sim3d s;
  s.scale = 3;
  s.rotation = a.rotation;
  s.translation = a.translation;
  EXPECT_NEAR((s.Inverse() * (s * x) - x).norm(), 0.0, 1e-12);
}

}  // namespace
}  // namespace psfm
