#include "parallel/pair_match_cache.h"

#include <gtest/gtest.h>

namespace psfm {
namespace {

TEST(PairMatchCache, EvictsLeastRecentlyUsedBeyondTheBound) {
  PairMatchCache cache(/*max_bytes=*/3 * 8);
  cache.Insert(1, {{0, 0}});
  cache.Insert(2, {{1, 1}});
  cache.Insert(3, {{2, 2}});
  ASSERT_NE(cache.Find(1), nullptr);  // 1 is now the most recent: 2 goes first
  cache.Insert(4, {{3, 3}});
  EXPECT_EQ(cache.Find(2), nullptr);
  EXPECT_NE(cache.Find(1), nullptr);
  EXPECT_NE(cache.Find(3), nullptr);
  EXPECT_NE(cache.Find(4), nullptr);
  EXPECT_EQ(cache.bytes(), 24u);
  cache.Insert(5, std::vector<FeatureMatch>(4));  // larger than the bound: not stored
  EXPECT_EQ(cache.Find(5), nullptr);
  EXPECT_EQ(cache.peak_bytes(), 24u);
}

TEST(PairMatchCache, FindReturnsTheStoredMatchesAndAZeroBoundDisablesIt) {
  PairMatchCache cache(/*max_bytes=*/1024);
  EXPECT_EQ(cache.Find(7), nullptr);
  cache.Insert(7, {{3, 4}, {5, 6}});
  const std::vector<FeatureMatch>* m = cache.Find(7);
  ASSERT_NE(m, nullptr);
  ASSERT_EQ(m->size(), 2u);
  EXPECT_EQ((*m)[1].idx1, 5u);
  EXPECT_EQ((*m)[1].idx2, 6u);
  cache.Insert(7, {{9, 9}});  // a pair already held is not replaced
  EXPECT_EQ(cache.Find(7)->size(), 2u);
  EXPECT_EQ(cache.bytes(), 16u);
  PairMatchCache off(0);
  off.Insert(1, {{0, 0}});
  EXPECT_EQ(off.Find(1), nullptr);
  EXPECT_EQ(off.bytes(), 0u);
}

}  // namespace
}  // namespace psfm
