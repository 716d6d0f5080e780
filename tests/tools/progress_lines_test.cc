#include <gtest/gtest.h>

#include "tools/command.h"

namespace psfm::cli {
namespace {

TEST(ProgressLines, PrintsAPlainLineEveryFiveSecondsAndTheFinishedLineOnce) {
  ProgressLines lines(false);
  EXPECT_EQ(*lines.Next("match", 0, 100, 10.0), "match: 0/100 (0.0%)\n");  // no interval measured yet
  EXPECT_FALSE(lines.Next("match", 10, 100, 12.0).has_value());          // within 5 s of the last line
  EXPECT_EQ(*lines.Next("match", 50, 100, 20.0), "match: 50/100 (50.0%, 5.0/s, ETA 10s)\n");
  EXPECT_EQ(*lines.Next("match", 100, 100, 20.5), "match: 100/100 (100.0%, 9.5/s, ETA 0s)\n");
  // Completion reported again (e.g. by every leaf of a tree): not printed again.
  EXPECT_FALSE(lines.Next("match", 100, 100, 20.6).has_value());
  EXPECT_FALSE(lines.Next("match", 100, 100, 20.9).has_value());
  // The stage runs again from below its total: a new run with its own clock.
  EXPECT_FALSE(lines.Next("match", 1, 4, 21.0).has_value());
  EXPECT_EQ(*lines.Next("match", 4, 4, 23.0), "match: 4/4 (100.0%, 2.0/s, ETA 0s)\n");
}

TEST(ProgressLines, NoRateForAStageFirstReportedAsFinished) {
  ProgressLines lines(false);
  EXPECT_EQ(*lines.Next("Query", 75, 75, 1.0), "Query: 75/75 (100.0%)\n");
  EXPECT_FALSE(lines.Next("Query", 75, 75, 1.0).has_value());
}

TEST(ProgressLines, SlowStagesReadPerMinuteOrHour) {
  ProgressLines lines(false);
  EXPECT_EQ(*lines.Next("map", 0, 28, 0.0), "map: 0/28 (0.0%)\n");
  EXPECT_EQ(*lines.Next("map", 3, 28, 60.0), "map: 3/28 (10.7%, 3.0/min, ETA 500s)\n");
  ProgressLines slow(false);
  EXPECT_EQ(*slow.Next("job", 0, 10, 0.0), "job: 0/10 (0.0%)\n");
  EXPECT_EQ(*slow.Next("job", 1, 10, 3600.0), "job: 1/10 (10.0%, 1.0/h, ETA 32400s)\n");
}

TEST(ProgressLines, TerminalBarEndsTheLineWhenFinished) {
  ProgressLines lines(true);
  const std::string half = *lines.Next("extract", 0, 2, 0.0);
  EXPECT_EQ(half.substr(0, 1), "\r");
  EXPECT_EQ(half.find('\n'), std::string::npos);
  const std::string done = *lines.Next("extract", 2, 2, 1.0);
  EXPECT_NE(done.find("[##############################] 2/2 100.0%, 2.0/s, ETA 0s"), std::string::npos) << done;
  EXPECT_EQ(done.back(), '\n');
}

}  // namespace
}  // namespace psfm::cli
