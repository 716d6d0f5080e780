#include "parallel/match_source.h"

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

TEST_F(MatchSourceTest, OnDemandDropsWeakPairsAndHoldsNothing) {
  const DatabaseMatchSource on_demand(database_, /*min_num_inliers=*/40);
  const PairMatches got = on_demand.MatchesBetween(Ids(0, 10), Ids(10, 20));
  EXPECT_EQ(got, Expected(Ids(0, 10), Ids(10, 20), 40));
  EXPECT_LT(got.size(), Expected(Ids(0, 10), Ids(10, 20), 0).size());  // some pairs are weak
  EXPECT_EQ(on_demand.NumResidentMatches(), 0u);
  size_t all = 0;
  for (const MapperPair& p : workspace_->block.input.pairs) all += p.matches.size();
  EXPECT_EQ(InMemoryMatchSource(workspace_->block.input).NumResidentMatches(), all);
}

}  // namespace
}  // namespace psfm
