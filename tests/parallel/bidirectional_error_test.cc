#include "parallel/bidirectional_error.h"

#include <gtest/gtest.h>

namespace psfm {
namespace {

// One camera per model at the origin looking along +Z (identity pose), f = 100, c = (0, 0).
Reconstruction OneViewModel(image_t image_id, const Eigen::Vector3d& xyz, const Eigen::Vector2d& observed) {
  Reconstruction rec;
  rec.cameras[1] = Camera::Pinhole(1, 200, 200, 100, 100, 0, 0);
  Image image;
  image.image_id = image_id;
  image.camera_id = 1;
  image.registered = true;
  image.points2D.resize(1);
  image.points2D[0].xy = observed;
  rec.images[image_id] = image;
  Point3D point;
  point.xyz = xyz;
  point.track = {{image_id, 0}};
  rec.points3D[1] = point;
  rec.images[image_id].points2D[0].point3D_id = 1;
  return rec;
}

TEST(BidirectionalReprojectionError, ExactOnHandMadeCase) {
  // T = ref_from_source: scale 2, shift (1, 0, 0). s = (0, 0, 5) -> T s = (1, 0, 10).
  Sim3d ref_from_source;
  ref_from_source.scale = 2;
  ref_from_source.translation = Eigen::Vector3d(1, 0, 0);
  // Source sees s at its true projection (0, 0); reference sees r = (1, 0, 10) at (10, 0) + (3, 4).
  const Reconstruction source = OneViewModel(1, {0, 0, 5}, {0, 0});
  const Reconstruction reference = OneViewModel(2, {1, 0, 10}, {13, 4});
  const BidirectionalReprojectionError error(source, reference, {{1, 1, 1}});
  ASSERT_EQ(error.size(), 1u);
  // Reference term: |P(T s) - x|^2 = |(10, 0) - (13, 4)|^2 = 25; source term: T^-1 r = s -> 0.
  EXPECT_DOUBLE_EQ(error.SquaredError(ref_from_source, 0), 25.0 / 2.0);
  // Identity transform: T s = (0, 0, 5) projects to (0, 0): |(0,0)-(13,4)|^2 = 185;
  // r = (1, 0, 10) in the source camera projects to (10, 0): |(10, 0) - (0, 0)|^2 = 100.
  EXPECT_DOUBLE_EQ(error.SquaredError(Sim3d(), 0), (185.0 + 100.0) / 2.0);
  // The RANSAC residual is the same function.
  EXPECT_DOUBLE_EQ(error.AsResidual()(ref_from_source, 0), 12.5);
  EXPECT_EQ(error.source_points()[0], Eigen::Vector3d(0, 0, 5));
  EXPECT_EQ(error.reference_points()[0], Eigen::Vector3d(1, 0, 10));
}

TEST(BidirectionalReprojectionError, ZeroForTheTrueTransformWithManyViews) {
  Sim3d ref_from_source;
  ref_from_source.scale = 0.5;
  ref_from_source.rotation = Eigen::AngleAxisd(0.3, Eigen::Vector3d(0, 0, 1));
  ref_from_source.translation = Eigen::Vector3d(0.2, -0.1, 1.0);
  const Eigen::Vector3d s(0.4, -0.3, 6);
  const Eigen::Vector3d r = ref_from_source * s;
  Reconstruction source, reference;
  source.cameras[1] = reference.cameras[1] = Camera::Pinhole(1, 800, 600, 500, 500, 400, 300);
  for (image_t id = 1; id <= 3; ++id) {
    for (Reconstruction* rec : {&source, &reference}) {
      Image image;
      image.image_id = id;
      image.camera_id = 1;
      image.registered = true;
      image.cam_from_world.translation = Eigen::Vector3d(0.3 * id, 0, 0);
      const Eigen::Vector3d xyz = rec == &source ? s : r;
      Eigen::Vector2d uv;
      ASSERT_TRUE(ProjectToImage(rec->cameras[1], image.cam_from_world * xyz, &uv));
      image.points2D.resize(1);
      image.points2D[0].xy = uv;
      rec->images[id] = image;
    }
  }
  AddPoint3D(&source, s, {{1, 0}, {2, 0}, {3, 0}});
  AddPoint3D(&reference, r, {{1, 0}, {2, 0}, {3, 0}});
  const BidirectionalReprojectionError error(source, reference, {{1, 1, 3}});
  EXPECT_NEAR(error.SquaredError(ref_from_source, 0), 0.0, 1e-18);
  EXPECT_GT(error.SquaredError(Sim3d(), 0), 1.0);
}

TEST(BidirectionalReprojectionError, BehindCameraIsPenalised) {
  const Reconstruction source = OneViewModel(1, {0, 0, 5}, {0, 0});
  const Reconstruction reference = OneViewModel(2, {0, 0, 5}, {0, 0});
  Sim3d flip;
  flip.rotation = Eigen::AngleAxisd(M_PI, Eigen::Vector3d(1, 0, 0));  // z -> -z
  const BidirectionalReprojectionError error(source, reference, {{1, 1, 1}});
  EXPECT_EQ(error.SquaredError(flip, 0), BidirectionalReprojectionError::kBehindPenalty);
}

}  // namespace
}  // namespace psfm
