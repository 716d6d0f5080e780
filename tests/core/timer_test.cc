#include "core/timer.h"

#include <thread>
#include <vector>

#include <gtest/gtest.h>

namespace psfm {
namespace {

TEST(Timer, MeasuresElapsedTime) {
  Timer t;
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_GE(t.ElapsedSeconds(), 0.015);
  t.Restart();
  EXPECT_LT(t.ElapsedSeconds(), 0.015);
}

TEST(PeakMemory, GrowsWithAllocation) {
  const size_t before = PeakMemoryBytes();
  ASSERT_GT(before, 0u);
  std::vector<char> block(64 << 20, 1);  // 64 MiB, touched
  volatile char sink = block[block.size() / 2];
  (void)sink;
  EXPECT_GE(PeakMemoryBytes(), before + (48u << 20));
  EXPECT_GE(CurrentMemoryBytes(), 48u << 20);
}

}  // namespace
}  // namespace psfm
