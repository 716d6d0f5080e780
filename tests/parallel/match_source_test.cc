#include "parallel/match_source.h"

#include <filesystem>
#include <set>

#include <gtest/gtest.h>

#include "testing/parallel_workspace.h"

namespace psfm {
namespace {

// A 20-image block in a database; the same block's MapperInput is the in-memory source.
class MatchSourceTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    SyntheticBlockOptions options;
    options.num_images = 20;
    options.points_per_image = 300;
    options.seed = 4;
    workspace_ = new testing::ParallelWorkspace(testing::MakeParallelWorkspace(options, "match_source"));
    database_ = new Database(workspace_->database_path, /*must_exist=*/true);
  }
  static void TearDownTestSuite() {
    delete database_;
    testing::RemoveParallelWorkspace(*workspace_);
    delete workspace_;
  }
  static std::vector<image_t> Ids(size_t from, size_t to) {
    std::vector<image_t> ids;
    for (const auto& kv : workspace_->block.input.images) ids.push_back(kv.first);
    return {ids.begin() + from, ids.begin() + to};
  }
  // The expected answer, straight from the block's pair list.
  static PairMatches Expected(const std::vector<image_t>& a, const std::vector<image_t>& b, size_t min_matches) {
    const std::set<image_t> sa(a.begin(), a.end()), sb(b.begin(), b.end());
    std::map<image_pair_t, std::vector<FeatureMatch>> by_pair;
    for (const MapperPair& p : workspace_->block.input.pairs) {
      const bool between = (sa.count(p.image_id1) && sb.count(p.image_id2)) || (sa.count(p.image_id2) && sb.count(p.image_id1));
      if (between && p.matches.size() >= min_matches) by_pair[PairId(p.image_id1, p.image_id2)] = p.matches;
    }
    return {by_pair.begin(), by_pair.end()};
  }
  static testing::ParallelWorkspace* workspace_;
  static Database* database_;
};
testing::ParallelWorkspace* MatchSourceTest::workspace_ = nullptr;
Database* MatchSourceTest::database_ = nullptr;

TEST_F(MatchSourceTest, BothStrategiesGiveTheSameMatches) {
  const InMemoryMatchSource memory(workspace_->block.input);
  const DatabaseMatchSource on_demand(database_, /*min_num_inliers=*/0);
  const std::vector<std::pair<std::vector<image_t>, std::vector<image_t>>> queries = {
      {Ids(0, 10), Ids(10, 20)},  // two disjoint halves
      {Ids(0, 12), Ids(8, 20)},   // overlapping sets: shared images pair with either side
      {Ids(3, 4), Ids(0, 20)},    // one image against all
      {Ids(5, 6), Ids(5, 6)}};    // a lone image: no pair
  size_t total = 0;
  for (const auto& [a, b] : queries) {
    const PairMatches expected = Expected(a, b, 0);
    const PairMatches from_memory = memory.MatchesBetween(a, b);
    const PairMatches from_database = on_demand.MatchesBetween(a, b);
    EXPECT_EQ(from_memory, expected);
    EXPECT_EQ(from_database, expected);
    EXPECT_EQ(memory.MatchesBetween(b, a), expected);  // symmetric in its arguments
    total += expected.size();
  }
  EXPECT_GT(total, 20u);
  EXPECT_TRUE(memory.MatchesBetween(Ids(5, 6), Ids(5, 6)).empty());
  // Images and cameras agree too.
  for (image_t id : Ids(0, 20)) {
    const auto a = memory.ReadImage(id), b = on_demand.ReadImage(id);
    ASSERT_TRUE(a && b) << id;
    EXPECT_EQ(a->name, b->name);
    EXPECT_EQ(a->camera_id, b->camera_id);
    ASSERT_EQ(a->keypoints.size(), b->keypoints.size());
    for (size_t k = 0; k < a->keypoints.size(); ++k) EXPECT_LT((a->keypoints[k] - b->keypoints[k]).norm(), 1e-3);
    const auto ca = memory.ReadCamera(a->camera_id), cb = on_demand.ReadCamera(a->camera_id);
    ASSERT_TRUE(ca && cb);
    EXPECT_EQ(ca->params, cb->params);
  }
  EXPECT_FALSE(memory.ReadImage(9999).has_value());
  EXPECT_FALSE(on_demand.ReadImage(9999).has_value());
  EXPECT_FALSE(memory.ReadCamera(9999).has_value());
}

TEST_F(MatchSourceTest, OnDemandDropsWeakPairsAndHoldsOnlyItsCache) {
  const DatabaseMatchSource on_demand(database_, /*min_num_inliers=*/40);
  const PairMatches got = on_demand.MatchesBetween(Ids(0, 10), Ids(10, 20));
  EXPECT_EQ(got, Expected(Ids(0, 10), Ids(10, 20), 40));
  EXPECT_LT(got.size(), Expected(Ids(0, 10), Ids(10, 20), 0).size());  // some pairs are weak
  size_t got_matches = 0;
  for (const auto& pm : got) got_matches += pm.second.size();
  EXPECT_EQ(on_demand.NumResidentMatches(), got_matches);  // the cache: the pairs read so far
  EXPECT_EQ(DatabaseMatchSource(database_, 40, 0).NumResidentMatches(), 0u);
  size_t all = 0;
  for (const MapperPair& p : workspace_->block.input.pairs) all += p.matches.size();
  EXPECT_EQ(InMemoryMatchSource(workspace_->block.input).NumResidentMatches(), all);
}

// The query-I/O bound: a query reads the blobs of its own pairs only, however many other pairs
// the database holds; a repeated query is answered from the cache.
TEST_F(MatchSourceTest, RowsReadPerQueryIndependentOfDatabaseSize) {
  const std::string big_path = workspace_->dir + "/big.db";
  std::filesystem::copy_file(workspace_->database_path, big_path, std::filesystem::copy_options::overwrite_existing);
  {
    Database big(big_path, /*must_exist=*/true);
    DatabaseTransaction transaction(&big);
    TwoViewGeometryRecord geometry;
    geometry.config = TwoViewConfig::kCalibrated;
    for (point2D_t k = 0; k < 50; ++k) geometry.inliers.push_back({k, k});
    for (image_t i = 1000; i < 1200; ++i)  // 2,000 extra pairs among 200 other images
      for (image_t j = i + 1; j <= i + 10; ++j) big.WriteTwoViewGeometry(i, j, geometry);
    transaction.Commit();
  }
  const Database big(big_path, DatabaseMode::kReadOnly);
  const DatabaseMatchSource small_source(database_, 0), big_source(&big, 0);
  const PairMatches expected = Expected(Ids(0, 10), Ids(10, 20), 0);
  EXPECT_EQ(small_source.MatchesBetween(Ids(0, 10), Ids(10, 20)), expected);
  EXPECT_EQ(big_source.MatchesBetween(Ids(0, 10), Ids(10, 20)), expected);
  const MatchIoStats s = small_source.IoStats(), b = big_source.IoStats();
  EXPECT_EQ(s.rows_read, expected.size());  // exactly the pairs of the query
  EXPECT_EQ(b.rows_read, s.rows_read);
  EXPECT_EQ(b.bytes_read, s.bytes_read);
  size_t bytes = 0;
  for (const auto& pm : expected) bytes += 8 * pm.second.size();
  EXPECT_EQ(s.bytes_read, bytes);
  EXPECT_EQ(b.index_rows, s.index_rows + 2000);  // the one-time pair index sees every pair
  // Again: every pair from the cache, nothing read.
  EXPECT_EQ(big_source.MatchesBetween(Ids(0, 10), Ids(10, 20)), expected);
  EXPECT_EQ(big_source.IoStats().rows_read, b.rows_read);
  EXPECT_EQ(big_source.IoStats().cache_hits, expected.size());
  // Without a cache the repeated query reads its rows again, and no more.
  const DatabaseMatchSource uncached(&big, 0, /*cache_max_bytes=*/0);
  uncached.MatchesBetween(Ids(0, 10), Ids(10, 20));
  EXPECT_EQ(uncached.MatchesBetween(Ids(0, 10), Ids(10, 20)), expected);
  EXPECT_EQ(uncached.IoStats().rows_read, 2 * expected.size());
  EXPECT_EQ(uncached.NumResidentMatches(), 0u);
}

}  // namespace
}  // namespace psfm
