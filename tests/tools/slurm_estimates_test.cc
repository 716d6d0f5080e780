// The --mem estimates of --executor slurm against the peaks measured with
// bench/slurm_memory_estimates.sh (MeasuredPeaks), and the shard-count rule.
#include "tools/slurm_estimates.h"

#include <algorithm>
#include <cstdio>

#include <gtest/gtest.h>

#include "core/check.h"

namespace psfm::cli {
namespace {

TEST(SlurmEstimates, CoverEveryMeasuredPeakByAtMost3x) {
  ASSERT_GE(MeasuredPeaks().size(), 10u);
  for (const MeasuredPeak& m : MeasuredPeaks()) {
    const int estimate = EstimateFromSpec(m.spec);
    std::printf("%-58s measured %6.0f MiB, estimate %6d MiB (%.2fx)\n", m.name, m.peak_mib, estimate,
                estimate / m.peak_mib);
    EXPECT_GE(estimate, m.peak_mib) << m.name << " (" << m.spec << ")";
    // kMinMemMiB is asked even of tiny elements: the 3x bound holds above it.
    EXPECT_LE(estimate, std::max(3 * m.peak_mib, static_cast<double>(kMinMemMiB))) << m.name << " (" << m.spec << ")";
  }
}

TEST(SlurmEstimates, GrowWithTheirInputs) {
  EXPECT_GT(ExtractMemMiB(2, 5760000), ExtractMemMiB(1, 5760000));
  EXPECT_GT(ExtractMemMiB(1, 7680000), ExtractMemMiB(1, 5760000));
  EXPECT_GT(MatchMemMiB(50, 8192, 1), MatchMemMiB(8, 8192, 1));
  EXPECT_GT(PairsMemMiB(4000, 8192), PairsMemMiB(100, 8192));
  EXPECT_GT(JobMemMiB(2000000), JobMemMiB(100000));
  EXPECT_EQ(JobMemMiB(0), kMinMemMiB);
  // A 50-image block of 8192 features (the default block): the per-feature term dominates.
  EXPECT_GT(MatchMemMiB(50, 8192, 1), 2 * MatchMemMiB(2, 8192, 1));
}

TEST(SlurmEstimates, SpecErrorsAreInputErrors) {
  EXPECT_EQ(EstimateFromSpec("job:0"), kMinMemMiB);
  EXPECT_THROW(EstimateFromSpec("extract:5760000"), InputError);
  EXPECT_THROW(EstimateFromSpec("match:4:x:1"), InputError);
  EXPECT_THROW(EstimateFromSpec("job:-3"), InputError);
  EXPECT_THROW(EstimateFromSpec("mystery:1"), InputError);
}

// shards = ceil(items x seconds per item / (kTargetShardSeconds x cpus)), at least max_running,
// at most items; a requested count wins (at most items).
TEST(SlurmEstimates, ShardCountRule) {
  const double image_s = ExtractSecondsPerImage(5760000);  // brighton_beach as SIFT sees it
  EXPECT_NEAR(image_s, kExtractSecondsPerMegapixel * 5.76, 1e-9);
  // 1,000 such images: 1,000 x 5.76 s = 5,760 s of one CPU -> 10 shards of ~576 s.
  EXPECT_EQ(ShardCount(0, 1000, image_s, 1, 0), 10u);
  EXPECT_EQ(ShardCount(0, 1000, image_s, 2, 0), 5u);    // 2 CPUs per element: half as many
  EXPECT_EQ(ShardCount(0, 1000, image_s, 1, 50), 50u);  // every allowed slot gets work
  EXPECT_EQ(ShardCount(0, 10, image_s, 1, 0), 1u);      // 58 s of work: one element
  EXPECT_EQ(ShardCount(0, 10, image_s, 1, 50), 10u);    // never more shards than items
  EXPECT_EQ(ShardCount(7, 1000, image_s, 1, 50), 7u);   // --slurm-extract-shards wins
  EXPECT_EQ(ShardCount(5000, 1000, image_s, 1, 0), 1000u);
  EXPECT_EQ(ShardCount(0, 0, image_s, 1, 0), 1u);
  // Pairs: 20,000 at 8192 features = 20,000 x 1.5 s -> 50 shards of 600 s; at 800 features the
  // per-pair time is (800/8192)^2 of that: one shard.
  EXPECT_NEAR(MatchSecondsPerPair(8192), kMatchSecondsPerPair, 1e-12);
  EXPECT_EQ(ShardCount(0, 20001, MatchSecondsPerPair(8192), 1, 0), 51u);
  EXPECT_EQ(ShardCount(0, 19999, MatchSecondsPerPair(8192), 1, 0), 50u);
  EXPECT_EQ(ShardCount(0, 20000, MatchSecondsPerPair(800), 1, 0), 1u);
  // Every default shard then runs at most about the target (one shard of a small survey is less).
  for (size_t items : {1u, 63u, 64u, 65u, 1000u, 4000u}) {
    const size_t n = ShardCount(0, items, image_s, 1, 0);
    EXPECT_LE((items + n - 1) / n * image_s, kTargetShardSeconds + image_s) << items;
  }
}

}  // namespace
}  // namespace psfm::cli
