#include "scene/mapper_input.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>

#include "core/check.h"

namespace psfm {
namespace {

namespace fs = std::filesystem;

// A database with 3 images of one camera; pairs (1,2) with 20 inliers, (2,3) with 5.
std::string MakeDatabase(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("psfm_mapper_input_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string path = (dir / "db.sqlite").string();
  Database db(path);
  const camera_t cam = db.WriteCamera(Camera::Pinhole(kInvalidCameraId, 640, 480, 500, 500, 320, 240));
  for (int i = 1; i <= 3; ++i) {
    ImageRecord r;
    r.name = "img" + std::to_string(i) + ".jpg";
    r.camera_id = cam;
    const image_t id = db.WriteImage(r);
    std::vector<Keypoint> kps(30);
    for (int k = 0; k < 30; ++k) kps[k].x = static_cast<float>(10 * i + k), kps[k].y = static_cast<float>(k);
    db.WriteKeypoints(id, kps);
  }
  TwoViewGeometryRecord g12, g23;
  g12.config = g23.config = TwoViewConfig::kCalibrated;
  for (point2D_t k = 0; k < 20; ++k) g12.inliers.push_back({k, static_cast<point2D_t>(29 - k)});
  for (point2D_t k = 0; k < 5; ++k) g23.inliers.push_back({k, k});
  db.WriteTwoViewGeometry(1, 2, g12);
  db.WriteTwoViewGeometry(2, 3, g23);
  return path;
}

TEST(LoadMapperInput, LoadsAllImagesAndStrongPairs) {
  const Database db(MakeDatabase("all"), true);
  const MapperInput input = LoadMapperInput(db, {}, 15);
  ASSERT_EQ(input.images.size(), 3u);
  ASSERT_EQ(input.cameras.size(), 1u);
  EXPECT_EQ(input.images.at(2).keypoints.size(), 30u);
  EXPECT_EQ(input.images.at(3).keypoints[4], Eigen::Vector2d(34, 4));
  EXPECT_EQ(input.images.at(1).name, "img1.jpg");
  ASSERT_EQ(input.pairs.size(), 1u);  // (2, 3) has only 5 inliers
  EXPECT_EQ(input.pairs[0].image_id1, 1u);
  EXPECT_EQ(input.pairs[0].image_id2, 2u);
  EXPECT_EQ(input.pairs[0].matches.size(), 20u);
  EXPECT_EQ(input.pairs[0].matches[3], (FeatureMatch{3, 26}));
  EXPECT_EQ(LoadMapperInput(db, {}, 1).pairs.size(), 2u);
}

TEST(LoadMapperInput, LoadsOnlyTheSubset) {
  const Database db(MakeDatabase("subset"), true);
  const MapperInput input = LoadMapperInput(db, {3, 2}, 1);
  EXPECT_EQ(input.images.size(), 2u);
  EXPECT_EQ(input.images.count(1), 0u);
  ASSERT_EQ(input.pairs.size(), 1u);
  EXPECT_EQ(input.pairs[0].image_id1, 2u);
  EXPECT_THROW(LoadMapperInput(db, {2, 9}, 1), InputError);
}

}  // namespace
}  // namespace psfm
