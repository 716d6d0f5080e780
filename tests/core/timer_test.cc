#include "core/timer.h"

#include <chrono>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

namespace psfm {
namespace {

double Seconds(std::chrono::steady_clock::time_point a, std::chrono::steady_clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

// Bracketed by the steady clock read around each call, so the bounds hold however loaded the
// machine is: a timer that runs slow or fast, or a Restart that does not reset, fails.
TEST(Timer, MeasuresElapsedTime) {
  const auto before_start = std::chrono::steady_clock::now();
  Timer t;
  const auto after_start = std::chrono::steady_clock::now();
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  const auto before_read = std::chrono::steady_clock::now();
  const double elapsed = t.ElapsedSeconds();
  const auto after_read = std::chrono::steady_clock::now();
  EXPECT_GE(elapsed, 0.020);  // sleep_for waits at least its duration
  EXPECT_GE(elapsed, Seconds(after_start, before_read));
  EXPECT_LE(elapsed, Seconds(before_start, after_read));

  std::this_thread::sleep_for(std::chrono::milliseconds(5));
  const auto before_restart = std::chrono::steady_clock::now();
  t.Restart();
  const auto after_restart = std::chrono::steady_clock::now();
  const double since_restart = t.ElapsedSeconds();
  const auto after_second_read = std::chrono::steady_clock::now();
  EXPECT_LE(since_restart, Seconds(before_restart, after_second_read));  // >= 25 ms if not reset
  EXPECT_GE(since_restart, 0.0);
  EXPECT_GE(t.ElapsedSeconds(), Seconds(after_restart, after_second_read));
}

// CPU time counts busy work on any thread and not sleeping.
TEST(ProcessCpuSeconds, CountsWorkOnEveryThreadNotSleep) {
  const double start = ProcessCpuSeconds();
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  const double after_sleep = ProcessCpuSeconds();
  EXPECT_LT(after_sleep - start, 0.03);
  // Another thread spins until the process has used 0.1 s more CPU, or 10 s of wall time pass
  // (a clock that does not count it).
  std::thread worker([] {
    const double begin = ProcessCpuSeconds();
    const Timer wall;
    volatile double x = 0;
    while (ProcessCpuSeconds() - begin < 0.1 && wall.ElapsedSeconds() < 10) x = x + 1;
  });
  worker.join();
  EXPECT_GE(ProcessCpuSeconds() - after_sleep, 0.1);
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
