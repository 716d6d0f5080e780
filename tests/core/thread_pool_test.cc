#include "core/thread_pool.h"

#include <atomic>
#include <numeric>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

namespace psfm {
namespace {

TEST(ParallelFor, VisitsEveryIndexOnce) {
  for (int threads : {1, 2, 4}) {
    std::vector<int> hits(1000, 0);
    ParallelFor(0, hits.size(), threads, [&](size_t i) { hits[i] += 1; });
    for (int h : hits) ASSERT_EQ(h, 1);
  }
}

TEST(ParallelFor, EmptyRangeDoesNothing) {
  std::atomic<int> calls{0};
  ParallelFor(5, 5, 2, [&](size_t) { ++calls; });
  ParallelFor(7, 3, 2, [&](size_t) { ++calls; });
  EXPECT_EQ(calls.load(), 0);
}

TEST(ParallelFor, RethrowsWorkerException) {
  EXPECT_THROW(ParallelFor(0, 100, 2,
                           [](size_t i) {
                             if (i == 37) throw std::runtime_error("boom");
                           }),
               std::runtime_error);
}

TEST(ResolveThreads, NonPositiveMeansAllCores) {
  EXPECT_EQ(ResolveThreads(0), HardwareThreads());
  EXPECT_EQ(ResolveThreads(-1), HardwareThreads());
  EXPECT_EQ(ResolveThreads(3), 3);
  EXPECT_GE(HardwareThreads(), 1);
}

}  // namespace
}  // namespace psfm
