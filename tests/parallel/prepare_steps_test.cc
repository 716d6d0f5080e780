#include "parallel/prepare_steps.h"

#include <unistd.h>

#include <filesystem>

#include <gtest/gtest.h>

#include "core/check.h"
#include "features/database.h"

namespace psfm {
namespace {

namespace fs = std::filesystem;

TEST(ShardSlice, ContiguousSlicesCoverEveryItemOnce) {
  EXPECT_EQ(ShardSlice(10, 3, 0), (std::pair<size_t, size_t>{0, 3}));
  EXPECT_EQ(ShardSlice(10, 3, 1), (std::pair<size_t, size_t>{3, 6}));
  EXPECT_EQ(ShardSlice(10, 3, 2), (std::pair<size_t, size_t>{6, 10}));
  EXPECT_EQ(ShardSlice(2, 4, 0), (std::pair<size_t, size_t>{0, 0}));  // more shards than items
  EXPECT_EQ(ShardSlice(2, 4, 3), (std::pair<size_t, size_t>{1, 2}));
  for (size_t n : {0, 1, 7, 1000})
    for (size_t k : {1, 2, 3, 64}) {
      size_t next = 0;
      for (size_t i = 0; i < k; ++i) {
        const auto [begin, end] = ShardSlice(n, k, i);
        EXPECT_EQ(begin, next);
        EXPECT_LE(end - begin, n / k + 1);
        next = end;
      }
      EXPECT_EQ(next, n);
    }
}

TEST(ShardPaths, AreUnderTheOutputsShardsFolder) {
  EXPECT_EQ(ExtractShardPath("out", 7), "out/shards/extract/00007.shard");
  EXPECT_EQ(MatchShardPath("out", 12345), "out/shards/match/12345.shard");
  EXPECT_EQ(PairsPath("/a/b"), "/a/b/shards/pairs.txt");
}

VerifiedPair HandMadePair(image_t id1, image_t id2, size_t num_inliers) {
  VerifiedPair p;
  p.id1 = id1;
  p.id2 = id2;
  for (point2D_t k = 0; k < num_inliers; ++k) p.matches.push_back({k, k});
  p.geometry.config = num_inliers ? TwoViewConfig::kCalibrated : TwoViewConfig::kDegenerate;
  if (num_inliers) p.geometry.inliers = p.matches;
  return p;
}

class GatherMatchShardsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = (fs::temp_directory_path() / ("psfm_prepare_steps_" + std::to_string(::getpid()))).string();
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    options_.output_dir = dir_;
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string dir_;
  PipelineOptions options_;
};

TEST_F(GatherMatchShardsTest, ImportsEveryShardInOrderAndKeepsPairsAlreadyVerified) {
  fs::create_directories(dir_ + "/shards/match");
  WriteMatchShard(MatchShardPath(dir_, 0), {HandMadePair(1, 2, 30), HandMadePair(1, 3, 0)}, {2.0, 100});
  WriteMatchShard(MatchShardPath(dir_, 1), {HandMadePair(2, 3, 20)}, {5.0, 300});
  Database db(dir_ + "/database.db");
  const StageRecord record = GatherMatchShards(options_, &db, 2);
  EXPECT_EQ(record.name, "match");
  EXPECT_EQ(db.NumVerifiedPairs(), 2u);
  EXPECT_EQ(db.ReadTwoViewGeometry(2, 3)->inliers.size(), 20u);
  EXPECT_GE(record.time_s, 5.0);  // the longest shard plus the gather
  EXPECT_NE(record.summary.find("2 verified pairs, 0 already verified; 2 shards: longest 5.0 s, all 7.0 s"),
            std::string::npos)
      << record.summary;
  // A second gather of the same shards keeps what is there.
  const StageRecord again = GatherMatchShards(options_, &db, 2);
  EXPECT_NE(again.summary.find("0 verified pairs, 3 already verified"), std::string::npos) << again.summary;
  EXPECT_EQ(db.ReadTwoViewGeometry(1, 2)->inliers.size(), 30u);
}

TEST_F(GatherMatchShardsTest, AMissingShardImportsNothingAndNamesIt) {
  fs::create_directories(dir_ + "/shards/match");
  WriteMatchShard(MatchShardPath(dir_, 0), {HandMadePair(1, 2, 30)}, {});
  WriteMatchShard(MatchShardPath(dir_, 2), {HandMadePair(2, 3, 30)}, {});
  Database db(dir_ + "/database.db");
  try {
    GatherMatchShards(options_, &db, 3);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("1 of 3 match shard(s) missing"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("00001.shard"), std::string::npos) << e.what();
  }
  EXPECT_EQ(db.NumVerifiedPairs(), 0u);
  EXPECT_EQ(db.NumMatchedPairs(), 0u);
}

}  // namespace
}  // namespace psfm
