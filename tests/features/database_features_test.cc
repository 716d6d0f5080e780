#include <sqlite3.h>

#include <cmath>

#include <gtest/gtest.h>

#include "core/check.h"
#include "features/database.h"
#include "testing/features_images.h"

namespace psfm {
namespace {

using testing::FeaturesTempDir;

// A database with `n` images (ids 1..n) on one camera.
void AddImages(Database* db, int n) {
  const camera_t cam = db->WriteCamera(Camera::Pinhole(kInvalidCameraId, 100, 100, 100, 100, 50, 50));
  for (int i = 0; i < n; ++i) {
    ImageRecord image;
    image.name = "img" + std::to_string(i) + ".jpg";
    image.camera_id = cam;
    db->WriteImage(image);
  }
}

TEST(PairId, ColmapConvention) {
  EXPECT_EQ(PairId(1, 2), 2147483647ULL + 2);
  EXPECT_EQ(PairId(2, 1), PairId(1, 2));
  EXPECT_EQ(PairIdToImages(PairId(7, 3)), std::make_pair(image_t(3), image_t(7)));
}

TEST(DatabaseFeatures, KeypointsAndDescriptorsRoundTrip) {
  FeaturesTempDir dir;
  Database db(dir.File("db.db"));
  AddImages(&db, 1);
  std::vector<Keypoint> keypoints = {{10.25f, 20.5f, 3.0f, 0.7f}, {1.f, 2.f, 1.5f, -2.5f}};
  Descriptors descriptors(2, 128);
  for (int c = 0; c < 128; ++c) {
    descriptors(0, c) = static_cast<uint8_t>(c);
    descriptors(1, c) = static_cast<uint8_t>(255 - c);
  }
  EXPECT_FALSE(db.ExistsKeypoints(1));
  db.WriteKeypoints(1, keypoints);
  db.WriteDescriptors(1, descriptors);
  EXPECT_TRUE(db.ExistsKeypoints(1));
  EXPECT_TRUE(db.ExistsDescriptors(1));
  EXPECT_EQ(db.NumKeypoints(1), 2u);
  const auto read = db.ReadKeypoints(1);
  ASSERT_EQ(read.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(read[i].x, keypoints[i].x);
    EXPECT_EQ(read[i].y, keypoints[i].y);
    EXPECT_NEAR(read[i].scale, keypoints[i].scale, 1e-5);
    EXPECT_NEAR(read[i].orientation, keypoints[i].orientation, 1e-5);
  }
  EXPECT_EQ(db.ReadDescriptors(1), descriptors);
  EXPECT_EQ(db.ReadDescriptors(5).rows(), 0);
  EXPECT_TRUE(db.ReadKeypoints(5).empty());

  // The stored blob is COLMAP's 6-column affine layout: a11 = s cos, a12 = -s sin, ...
  sqlite3* raw = nullptr;
  ASSERT_EQ(sqlite3_open(dir.File("db.db").c_str(), &raw), SQLITE_OK);
  sqlite3_stmt* stmt = nullptr;
  sqlite3_prepare_v2(raw, "SELECT rows, cols, data FROM keypoints WHERE image_id=1", -1, &stmt, nullptr);
  ASSERT_EQ(sqlite3_step(stmt), SQLITE_ROW);
  EXPECT_EQ(sqlite3_column_int(stmt, 0), 2);
  EXPECT_EQ(sqlite3_column_int(stmt, 1), 6);
  ASSERT_EQ(sqlite3_column_bytes(stmt, 2), 2 * 6 * 4);
  const float* row = static_cast<const float*>(sqlite3_column_blob(stmt, 2));
  EXPECT_EQ(row[0], 10.25f);
  EXPECT_NEAR(row[2], 3.0 * std::cos(0.7), 1e-6);
  EXPECT_NEAR(row[3], -3.0 * std::sin(0.7), 1e-6);
  EXPECT_NEAR(row[4], 3.0 * std::sin(0.7), 1e-6);
  EXPECT_NEAR(row[5], 3.0 * std::cos(0.7), 1e-6);
  sqlite3_finalize(stmt);
  sqlite3_close(raw);
}

TEST(DatabaseFeatures, MatchesStoredInSmallerIdOrder) {
  FeaturesTempDir dir;
  Database db(dir.File("db.db"));
  AddImages(&db, 3);
  const std::vector<FeatureMatch> m32 = {{5, 1}, {6, 2}};  // idx1 in image 3, idx2 in image 2
  db.WriteMatches(3, 2, m32);
  EXPECT_TRUE(db.ExistsMatches(2, 3));
  EXPECT_EQ(db.ReadMatches(3, 2), m32);
  EXPECT_EQ(db.ReadMatches(2, 3), (std::vector<FeatureMatch>{{1, 5}, {2, 6}}));
  EXPECT_TRUE(db.ReadMatches(1, 2).empty());
  EXPECT_EQ(db.ReadMatchedPairIds(), std::vector<image_pair_t>{PairId(2, 3)});
  EXPECT_EQ(db.NumMatchedPairs(), 1u);
}

TEST(DatabaseFeatures, TwoViewGeometrySwapTransposesAndInverts) {
  FeaturesTempDir dir;
  Database db(dir.File("db.db"));
  AddImages(&db, 2);
  TwoViewGeometryRecord g;
  g.config = TwoViewConfig::kCalibrated;
  g.inliers = {{3, 4}, {7, 8}};
  g.F << 0, -1, 2, 1, 0, -3, -2, 3, 0;
  g.E << 1, 2, 3, 4, 5, 6, 7, 8, 10;
  g.H << 2, 0, 1, 0, 2, 1, 0, 0, 1;
  db.WriteTwoViewGeometry(2, 1, g);  // given as (2, 1): stored as (1, 2)
  const auto same = db.ReadTwoViewGeometry(2, 1);
  ASSERT_TRUE(same.has_value());
  EXPECT_EQ(same->config, TwoViewConfig::kCalibrated);
  EXPECT_EQ(same->inliers, g.inliers);
  EXPECT_TRUE(same->F.isApprox(g.F));
  EXPECT_TRUE(same->E.isApprox(g.E));
  EXPECT_TRUE(same->H.isApprox(g.H));
  const auto swapped = db.ReadTwoViewGeometry(1, 2);
  ASSERT_TRUE(swapped.has_value());
  EXPECT_EQ(swapped->inliers, (std::vector<FeatureMatch>{{4, 3}, {8, 7}}));
  EXPECT_TRUE(swapped->F.isApprox(g.F.transpose()));
  EXPECT_TRUE(swapped->E.isApprox(g.E.transpose()));
  EXPECT_TRUE(swapped->H.isApprox(g.H.inverse()));
  EXPECT_TRUE(db.ExistsTwoViewGeometry(1, 2));
  EXPECT_EQ(db.NumVerifiedPairs(), 1u);
}

TEST(DatabaseFeatures, InlierMatchesAmongAndBetween) {
  FeaturesTempDir dir;
  Database db(dir.File("db.db"));
  AddImages(&db, 5);
  auto put = [&](image_t a, image_t b, int n) {
    TwoViewGeometryRecord g;
    g.config = n > 0 ? TwoViewConfig::kCalibrated : TwoViewConfig::kDegenerate;
    for (int i = 0; i < n; ++i) g.inliers.push_back({static_cast<point2D_t>(i), static_cast<point2D_t>(i + a)});
    db.WriteTwoViewGeometry(a, b, g);
  };
  put(1, 2, 3);
  put(2, 3, 4);
  put(1, 4, 5);
  put(4, 5, 6);
  put(3, 5, 0);  // degenerate: never returned
  const auto num = db.ReadTwoViewGeometryNumInliers();
  EXPECT_EQ(num.size(), 4u);
  EXPECT_EQ(db.ReadTwoViewGeometryPairIds().size(), 5u);

  const auto among = db.ReadInlierMatchesAmong({4, 2, 1});
  ASSERT_EQ(among.size(), 2u);
  EXPECT_EQ(among[0].first, PairId(1, 2));
  EXPECT_EQ(among[0].second.size(), 3u);
  EXPECT_EQ(among[0].second[2], (FeatureMatch{2, 3}));
  EXPECT_EQ(among[1].first, PairId(1, 4));

  const auto between = db.ReadInlierMatchesBetween({1, 2}, {3, 4, 5});
  ASSERT_EQ(between.size(), 2u);
  EXPECT_EQ(between[0].first, PairId(1, 4));
  EXPECT_EQ(between[1].first, PairId(2, 3));
  EXPECT_TRUE(db.ReadInlierMatchesBetween({1}, {5}).empty());

  // By key: the same matches as the scans, ordered id1 < id2 whatever order they were written in.
  EXPECT_EQ(db.ReadInlierMatches(PairId(1, 4)), between[0].second);
  EXPECT_EQ(db.ReadInlierMatches(PairId(2, 1)), among[0].second);
  put(5, 2, 2);  // written in the swapped order
  EXPECT_EQ(db.ReadInlierMatches(PairId(2, 5)), (std::vector<FeatureMatch>{{5, 0}, {6, 1}}));
  EXPECT_TRUE(db.ReadInlierMatches(PairId(3, 5)).empty());  // degenerate
  EXPECT_TRUE(db.ReadInlierMatches(PairId(1, 5)).empty());  // unknown
}

TEST(DatabaseFeatures, ResumesAfterInterruptedTransaction) {
  FeaturesTempDir dir;
  const std::string path = dir.File("db.db");
  {
    Database db(path);
    AddImages(&db, 2);
    db.WriteMatches(1, 2, {{0, 0}});
    db.BeginTransaction();
    db.WriteMatches(1, 2, {{1, 1}, {2, 2}});
    // destroyed inside the transaction (as an interrupted run would be): rolled back
  }
  Database db(path, true);
  EXPECT_EQ(db.NumImages(), 2u);
  EXPECT_EQ(db.ReadMatches(1, 2), (std::vector<FeatureMatch>{{0, 0}}));
}

}  // namespace
}  // namespace psfm
