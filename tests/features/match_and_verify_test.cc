#include <cstdio>
#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>

#include "core/check.h"
#include "features/matcher.h"
#include "features/shard_io.h"
#include "features/sift.h"
#include "testing/features_images.h"

namespace psfm {
namespace {

using testing::FeaturesTempDir;

Eigen::Matrix3d TestHomography() {
  Eigen::Matrix3d H;
  H << 0.95, -0.1, 30, 0.1, 0.95, -12, 5e-5, 2e-5, 1;
  return H;
}

// Images 1, 2 (a textured picture and its homography-warped copy) and 3 (unrelated texture).
void WriteScene(Database* db) {
  DatabaseTransaction transaction(db);
  const camera_t cam = db->WriteCamera(Camera::Pinhole(kInvalidCameraId, 400, 300, 350, 350, 199.5, 149.5));
  const GrayImage a = testing::MakeTexturedImage(400, 300, 11);
  const GrayImage images[3] = {a, testing::WarpImage(a, TestHomography(), 400, 300),
                               testing::MakeTexturedImage(400, 300, 12)};
  SiftOptions sift;
  sift.max_num_features = 1000;
  for (int i = 0; i < 3; ++i) {
    ImageRecord record;
    record.name = "img" + std::to_string(i + 1);
    record.camera_id = cam;
    const image_t id = db->WriteImage(record);
    const SiftFeatures f = ExtractSift(images[i], sift);
    db->WriteKeypoints(id, f.keypoints);
    db->WriteDescriptors(id, f.descriptors);
  }
  transaction.Commit();
}

// Inliers of pair (1, 2) that agree with the true homography within 4 px, and their number.
std::pair<size_t, size_t> VerifiedWarpedPair(bool guided) {
  FeaturesTempDir dir;
  Database db(dir.File("db.db"));
  WriteScene(&db);
  MatchingOptions options;
  options.num_threads = 1;
  options.guided_matching = guided;
  MatchAndVerifyPairs(&db, {{1, 2}}, options);
  const auto g = db.ReadTwoViewGeometry(1, 2);
  if (!g.has_value()) return {0, 0};
  if (!guided) {
    EXPECT_GE(db.ReadMatches(1, 2).size(), g->inliers.size());  // inliers of the putative matches
  }
  const auto k1 = db.ReadKeypoints(1), k2 = db.ReadKeypoints(2);
  size_t good = 0;
  for (const FeatureMatch& m : g->inliers) {
    const Eigen::Vector3d p = TestHomography() * Eigen::Vector3d(k1[m.idx1].x, k1[m.idx1].y, 1);
    if (std::hypot(p.x() / p.z() - k2[m.idx2].x, p.y() / p.z() - k2[m.idx2].y) < 4.0) ++good;
  }
  return {good, g->inliers.size()};
}

TEST(MatchAndVerifyPairs, GuidedMatchingAddsCorrectInliers) {
  const auto [good_plain, plain] = VerifiedWarpedPair(false);
  const auto [good_guided, guided] = VerifiedWarpedPair(true);
  std::printf("warped pair: %zu of %zu inliers correct without guided matching, %zu of %zu with\n", good_plain,
              plain, good_guided, guided);
  EXPECT_GT(plain, 150u);
  EXPECT_GT(good_guided, good_plain);
  EXPECT_GT(good_guided, 0.97 * guided);
}

TEST(MatchAndVerifyPairs, WarpedPairVerifiedUnrelatedPairNot) {
  FeaturesTempDir dir;
  Database db(dir.File("db.db"));
  WriteScene(&db);
  MatchingOptions options;
  options.num_threads = 1;
  std::vector<std::pair<std::string, size_t>> progress;
  const MatchingSummary s = MatchAndVerifyPairs(&db, {{2, 1}, {1, 3}, {1, 2}}, options,
                                                [&](const std::string& stage, size_t done, size_t) {
                                                  progress.emplace_back(stage, done);
                                                });
  EXPECT_EQ(s.num_pairs_requested, 2u);  // (2, 1) and (1, 2) are one pair
  EXPECT_EQ(s.num_pairs_matched, 2u);
  EXPECT_EQ(s.num_pairs_verified, 1u);
  ASSERT_FALSE(progress.empty());
  EXPECT_EQ(progress.back(), std::make_pair(std::string("match"), size_t(2)));
  EXPECT_GT(s.matching_seconds, 0.0);
  EXPECT_GT(s.verification_seconds, 0.0);
  EXPECT_GT(s.peak_memory_bytes, 0u);

  const auto g = db.ReadTwoViewGeometry(1, 2);
  ASSERT_TRUE(g.has_value());
  EXPECT_NE(g->config, TwoViewConfig::kDegenerate);
  EXPECT_GT(g->inliers.size(), 150u);
  // Guided matching (the default) may verify more matches than the putative ones.
  // Every inlier agrees with the true homography.
  const auto k1 = db.ReadKeypoints(1), k2 = db.ReadKeypoints(2);
  int good = 0;
  for (const FeatureMatch& m : g->inliers) {
    const Eigen::Vector3d p = TestHomography() * Eigen::Vector3d(k1[m.idx1].x, k1[m.idx1].y, 1);
    if (std::hypot(p.x() / p.z() - k2[m.idx2].x, p.y() / p.z() - k2[m.idx2].y) < 4.0) ++good;
  }
  EXPECT_GT(good, 0.97 * g->inliers.size());
  const auto bad = db.ReadTwoViewGeometry(1, 3);
  ASSERT_TRUE(bad.has_value());
  EXPECT_EQ(bad->config, TwoViewConfig::kDegenerate);
  EXPECT_TRUE(bad->inliers.empty());
  EXPECT_EQ(db.ReadTwoViewGeometryNumInliers().size(), 1u);

  // Resume: everything is already verified.
  const MatchingSummary again = MatchAndVerifyPairs(&db, {{1, 2}, {3, 1}, {2, 3}}, options);
  EXPECT_EQ(again.num_pairs_skipped, 2u);
  EXPECT_EQ(again.num_pairs_matched, 1u);  // only (2, 3) is new
}

TEST(MatchAndVerifyPairs, SameResultWithOneOrTwoThreadsAndSmallBlocksForEachEngine) {
  for (MatcherEngine engine : {MatcherEngine::kExact, MatcherEngine::kFlann}) {
    FeaturesTempDir dir;
    Database db1(dir.File("a.db")), db2(dir.File("b.db"));
    WriteScene(&db1);
    WriteScene(&db2);
    MatchingOptions options;
    options.matching.engine = engine;
    options.num_threads = 1;
    MatchAndVerifyPairs(&db1, ExhaustivePairs(db1), options);
    options.num_threads = 2;
    options.max_images_per_block = 2;  // one pair per block
    MatchAndVerifyPairs(&db2, ExhaustivePairs(db2), options);
    for (auto [a, b] : ExhaustivePairs(db1)) {
      EXPECT_EQ(db1.ReadMatches(a, b), db2.ReadMatches(a, b)) << MatcherEngineName(engine);
      EXPECT_EQ(db1.ReadTwoViewGeometry(a, b)->inliers, db2.ReadTwoViewGeometry(a, b)->inliers);
    }
    EXPECT_GT(db1.ReadMatches(1, 2).size(), 150u);
  }
}

TEST(MatchAndVerifyPairs, VerifiesStoredRawMatchesWithoutRematching) {
  FeaturesTempDir dir;
  Database db(dir.File("db.db"));
  WriteScene(&db);
  db.WriteMatches(1, 2, {{0, 0}, {1, 1}});  // too few to verify
  const MatchingSummary s = MatchAndVerifyPairs(&db, {{1, 2}}, MatchingOptions());
  EXPECT_EQ(s.num_pairs_matched, 0u);
  EXPECT_EQ(s.num_matches, 2u);
  EXPECT_EQ(db.ReadTwoViewGeometry(1, 2)->config, TwoViewConfig::kDegenerate);
}

TEST(MatchAndVerifyPairs, BadPairsAreInputErrors) {
  FeaturesTempDir dir;
  Database db(dir.File("db.db"));
  WriteScene(&db);
  EXPECT_THROW(MatchAndVerifyPairs(&db, {{1, 1}}, MatchingOptions()), InputError);
  EXPECT_THROW(MatchAndVerifyPairs(&db, {{1, 9}}, MatchingOptions()), InputError);
  MatchingOptions options;
  options.max_images_per_block = 1;
  EXPECT_THROW(MatchAndVerifyPairs(&db, {{1, 2}}, options), InputError);
}

// The Slurm executor's split: pair shards matched from a read-only database into shard files,
// imported later, give the database of the direct call.
TEST(MatchAndVerifyPairs, ShardFilesImportedGiveTheDirectResult) {
  FeaturesTempDir dir;
  Database direct(dir.File("direct.db")), sharded(dir.File("sharded.db"));
  WriteScene(&direct);
  WriteScene(&sharded);
  MatchingOptions options;
  options.num_threads = 2;
  MatchAndVerifyPairs(&direct, ExhaustivePairs(direct), options);
  const std::vector<std::pair<image_t, image_t>> all = ExhaustivePairs(sharded);
  const std::vector<std::vector<std::pair<image_t, image_t>>> shards = {{all[0]}, {all[1], all[2]}};
  for (size_t i = 0; i < shards.size(); ++i) {
    std::vector<VerifiedPair> results;
    const MatchingSummary s = MatchAndVerifyPairs(
        static_cast<const Database&>(sharded), shards[i], options,
        [&](std::vector<VerifiedPair>* block) { results.insert(results.end(), block->begin(), block->end()); });
    EXPECT_EQ(s.num_pairs_matched, shards[i].size());
    WriteMatchShard(dir.File("m" + std::to_string(i) + ".shard"), results, {1.5, 42});
  }
  EXPECT_EQ(sharded.NumMatchedPairs(), 0u);  // the sink wrote nothing into the database
  for (size_t i = 0; i < shards.size(); ++i) {
    ShardInfo info;
    WriteVerifiedPairs(&sharded, ReadMatchShard(dir.File("m" + std::to_string(i) + ".shard"), &info));
    EXPECT_EQ(info.seconds, 1.5);
    EXPECT_EQ(info.peak_memory_bytes, 42u);
  }
  for (auto [a, b] : all) {
    EXPECT_EQ(direct.ReadMatches(a, b), sharded.ReadMatches(a, b));
    const auto g1 = direct.ReadTwoViewGeometry(a, b), g2 = sharded.ReadTwoViewGeometry(a, b);
    ASSERT_TRUE(g1 && g2);
    EXPECT_EQ(g1->config, g2->config);
    EXPECT_EQ(g1->inliers, g2->inliers);
    EXPECT_EQ(g1->F, g2->F);
    EXPECT_EQ(g1->H, g2->H);
  }
  EXPECT_GT(sharded.ReadTwoViewGeometry(1, 2)->inliers.size(), 150u);
}

TEST(ShardFiles, TruncatedOrForeignFilesAreInputErrors) {
  FeaturesTempDir dir;
  Database db(dir.File("db.db"));
  WriteScene(&db);
  std::vector<VerifiedPair> results;
  MatchAndVerifyPairs(static_cast<const Database&>(db), {{1, 2}}, MatchingOptions(),
                      [&](std::vector<VerifiedPair>* block) { results = *block; });
  const std::string path = dir.File("m.shard");
  WriteMatchShard(path, results, {});
  EXPECT_EQ(ReadMatchShard(path).size(), 1u);
  EXPECT_THROW(ReadExtractionShard(path), InputError);  // a match shard is no extraction shard
  std::filesystem::resize_file(path, std::filesystem::file_size(path) - 10);
  EXPECT_THROW(ReadMatchShard(path), InputError);
  EXPECT_THROW(ReadMatchShard(dir.File("missing.shard")), InputError);
  // An extraction shard round trip keeps the features exactly.
  DescribedImage image;
  image.name = "a/b.jpg";
  image.ok = true;
  image.width = 400;
  image.height = 300;
  image.exif.make = "DJI";
  image.exif.focal_length_mm = 8.8;
  image.exif.gps = Eigen::Vector3d(47.1, 8.5, 500);
  image.features.keypoints = db.ReadKeypoints(1);
  image.features.descriptors = db.ReadDescriptors(1);
  DescribedImage bad;
  bad.name = "bad.jpg";
  bad.error = "not an image";
  WriteExtractionShard(dir.File("e.shard"), {image, bad}, {});
  const std::vector<DescribedImage> read = ReadExtractionShard(dir.File("e.shard"));
  ASSERT_EQ(read.size(), 2u);
  EXPECT_EQ(read[0].name, "a/b.jpg");
  EXPECT_EQ(read[0].exif.focal_length_mm, 8.8);
  EXPECT_FALSE(read[0].exif.focal_length_35mm.has_value());
  EXPECT_EQ(*read[0].exif.gps, Eigen::Vector3d(47.1, 8.5, 500));
  EXPECT_EQ(read[0].features.descriptors, image.features.descriptors);
  ASSERT_EQ(read[0].features.keypoints.size(), image.features.keypoints.size());
  EXPECT_EQ(read[0].features.keypoints.back().orientation, image.features.keypoints.back().orientation);
  EXPECT_FALSE(read[1].ok);
  EXPECT_EQ(read[1].error, "not an image");
}

TEST(ExhaustivePairs, AllPairsInIdOrder) {
  FeaturesTempDir dir;
  Database db(dir.File("db.db"));
  WriteScene(&db);
  EXPECT_EQ(ExhaustivePairs(db), (std::vector<std::pair<image_t, image_t>>{{1, 2}, {1, 3}, {2, 3}}));
}

}  // namespace
}  // namespace psfm
