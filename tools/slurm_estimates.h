// What `psfm reconstruct --executor slurm` asks of Slurm per element when the user gives no
// number: --mem from measured peak memory (not from formulas), and the shard counts of the
// extraction and matching arrays from measured run times. Every constant is the fit of a
// measurement; bench/slurm_memory_estimates.sh reproduces them and prints measured vs estimate,
// and MeasuredPeaks() keeps the measured cases so tests/tools/slurm_estimates_test.cc checks that
// each estimate covers its case (and by at most ~3x).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace psfm::cli {

// ---- memory (--mem, MiB) ---------------------------------------------------------------------
// Each estimate is kMemoryMargin x (fitted peak), at least kMinMemMiB.
constexpr double kMemoryMargin = 1.5;
constexpr int kMinMemMiB = 256;

// An extraction element (extract.sbatch): SIFT's float pyramid per thread (each thread
// describes one image at a time; the first octave is upsampled 2x), plus the process.
int ExtractMemMiB(int threads, long long pixels);
// A matching element (match.sbatch): the descriptors, keypoints and norms of one block of
// images (MatchingOptions::max_images_per_block), a working set per thread, plus the process.
int MatchMemMiB(int block_images, int max_features, int threads);
// The pairs and plan jobs (pairs.sbatch, plan.sbatch): the vocabulary tree over every
// descriptor of the survey, plus the process.
int PairsMemMiB(size_t num_images, int max_features);
// A reconstruction job (jobs.sbatch) or the merge (merge.sbatch) over `num_keypoints` keypoints
// (the sum of its images'; the merge: all images'): tracks, correspondences, BA.
int JobMemMiB(size_t num_keypoints);

// `--slurm-estimate KIND:ARGS` (bench/slurm_memory_estimates.sh): extract:PIXELS:THREADS,
// match:BLOCK_IMAGES:FEATURES:THREADS, pairs:IMAGES:FEATURES, job:KEYPOINTS -> MiB. Throws
// InputError.
int EstimateFromSpec(const std::string& spec);

// One measured case: the peak RSS of the element, and what it was run on.
struct MeasuredPeak {
  const char* name;  // e.g. "extract brighton_beach 2 images"
  const char* spec;  // the EstimateFromSpec spec of this case
  double peak_mib;   // "Maximum resident set size" of /usr/bin/time -v
};
const std::vector<MeasuredPeak>& MeasuredPeaks();

// ---- shard counts ----------------------------------------------------------------------------
// An extraction or matching element should run about kTargetShardSeconds: long enough that the
// scheduler's cost per element (seconds locally, often a minute of queueing on a busy cluster)
// stays small, short enough that the array spreads over the cluster and a lost element costs
// little. Times per item, CPU seconds (user + system of /usr/bin/time -v, the elements run as
// Slurm runs them; bench/slurm_memory_estimates.sh), 8192 features: extraction of 18
// brighton_beach images (5.76 megapixels as SIFT sees them) 73.9 s = 0.71 s per megapixel;
// matching + verification of 17 pairs of one 18-image block 15.8 s = 0.93 s per pair (exhaustive
// descriptor search: x (features / 8192)^2). The rule takes 1.0 s per megapixel and 1.5 s per
// pair: a cluster CPU may be slower than this machine's, and a shard longer than planned costs
// more than a shorter one.
constexpr double kTargetShardSeconds = 600;
constexpr double kExtractSecondsPerMegapixel = 1.0;
constexpr double kMatchSecondsPerPair = 1.5;

// The rule: shards = ceil(items x seconds per item / (kTargetShardSeconds x cpus)), at least
// max_running (every slot the user allows gets work), at most items, at least 1; `requested` > 0
// wins (at most items).
size_t ShardCount(int requested, size_t items, double seconds_per_item, int cpus, int max_running);
double ExtractSecondsPerImage(long long pixels);
double MatchSecondsPerPair(int max_features);

}  // namespace psfm::cli
