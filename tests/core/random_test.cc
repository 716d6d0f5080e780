#include "core/random.h"

#include <set>

#include <gtest/gtest.h>

namespace psfm {
namespace {

TEST(DeriveSeed, DeterministicAndDistinctPerStream) {
  EXPECT_EQ(DeriveSeed(42, 3), DeriveSeed(42, 3));
  std::set<uint64_t> seen;
  for (uint64_t s = 0; s < 1000; ++s) seen.insert(DeriveSeed(42, s));
  EXPECT_EQ(seen.size(), 1000u);
  EXPECT_NE(DeriveSeed(1, 0), DeriveSeed(2, 0));
}

TEST(MakeRng, SameStreamSameSequence) {
  Rng a = MakeRng(7, 11), b = MakeRng(7, 11), c = MakeRng(7, 12);
  for (int i = 0; i < 10; ++i) {
    const auto va = a(), vb = b();
    EXPECT_EQ(va, vb);
  }
  EXPECT_NE(MakeRng(7, 11)(), c());
}

}  // namespace
}  // namespace psfm
