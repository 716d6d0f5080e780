#include "parallel/common_points.h"

#include <filesystem>

#include <gtest/gtest.h>

#include "features/database.h"
#include "testing/parallel_scene.h"

namespace psfm {
namespace {

// A registered image with n unlinked keypoints.
Image MakeImage(image_t id, int n) {
  Image image;
  image.image_id = id;
  image.camera_id = 1;
  image.registered = true;
  image.points2D.resize(n);
  return image;
}

Reconstruction MakeModel(const std::vector<image_t>& ids) {
  Reconstruction rec;
  rec.cameras[1] = Camera::Pinhole(1, 100, 100, 100, 100, 50, 50);
  for (image_t id : ids) rec.images[id] = MakeImage(id, 4);
  return rec;
}

TEST(FindCommonPoints, HandMadePairsAndVotes) {
  Reconstruction source = MakeModel({1, 2});
  const point3D_t s1 = AddPoint3D(&source, {0, 0, 1}, {{1, 0}, {2, 0}});
  const point3D_t s2 = AddPoint3D(&source, {1, 0, 1}, {{1, 1}, {2, 1}});
  Reconstruction reference = MakeModel({3, 4});
  reference.next_point3D_id = 100;
  const point3D_t r1 = AddPoint3D(&reference, {0, 0, 2}, {{3, 0}, {4, 0}});
  const point3D_t r2 = AddPoint3D(&reference, {2, 0, 2}, {{3, 2}, {4, 2}});
  // s1 <-> r1 twice (1-3 and 2-4), s2 <-> r2 once (2-3, idx order by image id), one outlier
  // match s2 <-> r1, and one match to an unlinked reference keypoint.
  PairMatches matches = {{PairId(1, 3), {{0, 0}, {1, 0}, {3, 3}}},
                         {PairId(2, 3), {{1, 2}}},
                         {PairId(2, 4), {{0, 0}, {1, 3}}}};
  const std::vector<CommonPoint> common = FindCommonPoints(source, reference, matches);
  ASSERT_EQ(common.size(), 3u);
  EXPECT_EQ(common[0].source_point3D_id, s1);
  EXPECT_EQ(common[0].reference_point3D_id, r1);
  EXPECT_EQ(common[0].num_votes, 2);
  EXPECT_EQ(common[1].source_point3D_id, s2);
  EXPECT_EQ(common[1].reference_point3D_id, r1);
  EXPECT_EQ(common[1].num_votes, 1);
  EXPECT_EQ(common[2].source_point3D_id, s2);
  EXPECT_EQ(common[2].reference_point3D_id, r2);
  EXPECT_EQ(common[2].num_votes, 1);

  // Unique: s1-r1 (2 votes) first, so s2 can only keep r2.
  const std::vector<CommonPoint> unique = UniqueCommonPoints(common);
  ASSERT_EQ(unique.size(), 2u);
  EXPECT_EQ(unique[0].reference_point3D_id, r1);
  EXPECT_EQ(unique[1].source_point3D_id, s2);
  EXPECT_EQ(unique[1].reference_point3D_id, r2);
}

TEST(FindCommonPoints, SharedImageMapsToItself) {
  Reconstruction source = MakeModel({1, 2});
  const point3D_t s = AddPoint3D(&source, {0, 0, 1}, {{1, 0}, {2, 1}});
  Reconstruction reference = MakeModel({2, 5});
  const point3D_t r = AddPoint3D(&reference, {0, 0, 3}, {{2, 1}, {5, 0}});
  const std::vector<CommonPoint> common = FindCommonPoints(source, reference, PairMatches{});
  ASSERT_EQ(common.size(), 1u);
  EXPECT_EQ(common[0].source_point3D_id, s);
  EXPECT_EQ(common[0].reference_point3D_id, r);
}

TEST(FindCommonPoints, UnregisteredImagesAndNoMatchesGiveNothing) {
  Reconstruction source = MakeModel({1, 2});
  AddPoint3D(&source, {0, 0, 1}, {{1, 0}, {2, 0}});
  Reconstruction reference = MakeModel({3, 4});
  AddPoint3D(&reference, {0, 0, 1}, {{3, 0}, {4, 0}});
  reference.images[3].registered = false;
  reference.images[4].registered = false;
  EXPECT_TRUE(FindCommonPoints(source, reference, {{PairId(1, 3), {{0, 0}}}}).empty());
  EXPECT_TRUE(FindCommonPoints(MakeModel({1}), MakeModel({3}), PairMatches{}).empty());
}

// Halves of an exact scene: every point seen by both halves is found, with its true partner.
TEST(FindCommonPoints, SceneHalvesFindTruePartners) {
  testing::ParallelSceneOptions options;
  const testing::ParallelScene scene = testing::MakeParallelScene(options);
  const Reconstruction a = testing::SubModel(scene.ground_truth, {1, 2, 5, 6, 9, 10});
  const Reconstruction b = testing::SubModel(scene.ground_truth, {3, 4, 7, 8, 11, 12});
  const InMemoryMatchSource source(scene.input);
  CommonPointsStats stats;
  const std::vector<CommonPoint> common = FindCommonPoints(source, a, b, &stats);
  ASSERT_GT(common.size(), 50u);
  EXPECT_GT(stats.num_matches_loaded, 0u);
  for (const CommonPoint& c : common)  // exact scene: same ground point, same position
    EXPECT_LT((a.points3D.at(c.source_point3D_id).xyz - b.points3D.at(c.reference_point3D_id).xyz).norm(), 1e-9);
}

// On-demand (database) and all-at-once (memory) strategies give identical answers.
TEST(DatabaseMatchSource, SameAnswerAsInMemory) {
  testing::ParallelSceneOptions options;
  const testing::ParallelScene scene = testing::MakeParallelScene(options);
  const std::string dir = ::testing::TempDir() + "/psfm_common_points_db";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  Database db(dir + "/db.sqlite");
  {
    DatabaseTransaction tx(&db);
    for (const auto& [id, cam] : scene.input.cameras) db.WriteCamera(cam);
    for (const auto& [id, image] : scene.input.images) {
      ImageRecord record;
      record.image_id = id;
      record.name = image.name;
      record.camera_id = image.camera_id;
      db.WriteImage(record);
      std::vector<Keypoint> kps;
      for (const auto& xy : image.keypoints) kps.push_back({float(xy.x()), float(xy.y()), 1, 0});
      db.WriteKeypoints(id, kps);
    }
    for (const MapperPair& pair : scene.input.pairs) {
      TwoViewGeometryRecord geometry;
      geometry.config = TwoViewConfig::kCalibrated;
      geometry.inliers = pair.matches;
      db.WriteTwoViewGeometry(pair.image_id1, pair.image_id2, geometry);
    }
    tx.Commit();
  }
  const Reconstruction a = testing::SubModel(scene.ground_truth, {1, 2, 3, 5, 6});
  const Reconstruction b = testing::SubModel(scene.ground_truth, {3, 4, 7, 8, 11, 12});
  const DatabaseMatchSource on_demand(&db, 0);
  const InMemoryMatchSource all_at_once(scene.input);
  EXPECT_EQ(on_demand.NumResidentMatches(), 0u);
  EXPECT_GT(all_at_once.NumResidentMatches(), 0u);
  const auto m1 = on_demand.MatchesBetween(RegisteredImageIds(a), RegisteredImageIds(b));
  const auto m2 = all_at_once.MatchesBetween(RegisteredImageIds(a), RegisteredImageIds(b));
  ASSERT_EQ(m1.size(), m2.size());
  for (size_t i = 0; i < m1.size(); ++i) {
    EXPECT_EQ(m1[i].first, m2[i].first);
    EXPECT_EQ(m1[i].second, m2[i].second);
  }
  const auto c1 = FindCommonPoints(on_demand, a, b);
  const auto c2 = FindCommonPoints(all_at_once, a, b);
  ASSERT_EQ(c1.size(), c2.size());
  for (size_t i = 0; i < c1.size(); ++i) {
    EXPECT_EQ(c1[i].source_point3D_id, c2[i].source_point3D_id);
    EXPECT_EQ(c1[i].reference_point3D_id, c2[i].reference_point3D_id);
    EXPECT_EQ(c1[i].num_votes, c2[i].num_votes);
  }
  const auto image = on_demand.ReadImage(4);
  ASSERT_TRUE(image.has_value());
  EXPECT_EQ(image->keypoints.size(), scene.input.images.at(4).keypoints.size());
  EXPECT_FALSE(on_demand.ReadImage(999).has_value());
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace psfm
