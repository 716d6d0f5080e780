#include "tools/slurm_estimates.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/check.h"

namespace psfm::cli {
namespace {

// The fits, MiB unless said otherwise. Measured on the 2-core development machine (2026-12-17,
// bench/slurm_memory_estimates.sh: "Maximum resident set size" of /usr/bin/time -v; the cases
// and their peaks are MeasuredPeaks() below).
//  extraction: 76 MiB + 240 B per pixel (as SIFT sees it) per thread. brighton_beach
//    (3200x1800 after the 3200 px cap): 1,392 MiB with 1 thread, 2,708 / 2,695 / 2,733 MiB with 2
//    threads (4 / 8 / 18 images: the images in flight, not the shard's size, count);
//    boruszyn_kap (3200x2400): 1,825 MiB with 1 thread, 3,279 MiB with 2.
constexpr double kExtractBaseMiB = 76;
constexpr double kExtractBytesPerPixelPerThread = 240;
//  matching: 64 MiB + 16 MiB per thread + 0.78 KiB per feature of each image of a block
//    (brighton_beach, 8192 features: 4 images 105 / 121 MiB with 1 / 2 threads, 8 images 146 MiB,
//    18 images 210 MiB with 2 threads; the fit gives 105 / 121 / 146 / 208).
constexpr double kMatchBaseMiB = 64;
constexpr double kMatchMiBPerThread = 16;
constexpr double kMatchKiBPerBlockFeature = 0.78;
//  pairs / plan jobs: 64-78 MiB measured with 2-18 images (exhaustive pairs: no vocabulary tree);
//    beyond that from the data layout, not measured: retrieval keeps 1,500 features per image
//    (RetrievalOptions::num_features; 128 B descriptor + word + posting, ~0.2 KiB) and trains
//    on at most 500,000 of them as floats (0.5 KiB each).
constexpr double kPairsBaseMiB = 68;
constexpr double kPairsRetainedFeatures = 1500;
constexpr double kPairsKiBPerRetainedFeature = 0.2;
constexpr double kPairsTrainingDescriptors = 500000;
constexpr double kPairsKiBPerTrainingDescriptor = 0.5;
//  reconstruction jobs and the merge: 60 MiB + 1.2 KiB per keypoint of the job's images
//    (synthetic track-level blocks, where every keypoint is in a track: an upper bound per
//    keypoint for real images, most of whose keypoints match nothing). Jobs of 3,300-15,000
//    keypoints 67-78 MiB (the process); 115,500 / 133,650 keypoints (70 / 81 images of 1,650)
//    181 / 202 MiB, i.e. ~1.0 KiB per keypoint; the merge of 25,300 / 61,050 / 348,150 keypoints
//    85 / 132 / 382 MiB (the largest stage peak of its report.json; ~1 KiB per keypoint).
constexpr double kJobBaseMiB = 60;
constexpr double kJobKiBPerKeypoint = 1.2;

int Ask(double fitted_mib) {
  return std::max(kMinMemMiB, static_cast<int>(std::ceil(kMemoryMargin * fitted_mib)));
}

}  // namespace

int ExtractMemMiB(int threads, long long pixels) {
  return Ask(kExtractBaseMiB + std::max(1, threads) * kExtractBytesPerPixelPerThread * static_cast<double>(pixels) / 1048576.0);
}

int MatchMemMiB(int block_images, int max_features, int threads) {
  return Ask(kMatchBaseMiB + std::max(1, threads) * kMatchMiBPerThread +
             std::max(2, block_images) * kMatchKiBPerBlockFeature * max_features / 1024.0);
}

int PairsMemMiB(size_t num_images, int max_features) {
  const double retained = std::min<double>(max_features, kPairsRetainedFeatures) * static_cast<double>(num_images);
  return Ask(kPairsBaseMiB + retained * kPairsKiBPerRetainedFeature / 1024.0 +
             std::min(retained, kPairsTrainingDescriptors) * kPairsKiBPerTrainingDescriptor / 1024.0);
}

int JobMemMiB(size_t num_keypoints) {
  return Ask(kJobBaseMiB + kJobKiBPerKeypoint * static_cast<double>(num_keypoints) / 1024.0);
}

int EstimateFromSpec(const std::string& spec) {
  std::vector<std::string> parts;
  std::istringstream in(spec);
  for (std::string p; std::getline(in, p, ':');) parts.push_back(p);
  auto number = [&](size_t i) {
    try {
      size_t used = 0;
      const long long v = std::stoll(parts.at(i), &used);
      if (used != parts[i].size() || v < 0) throw std::invalid_argument("");
      return v;
    } catch (const std::exception&) {
      throw InputError("--slurm-estimate " + spec + ": field " + std::to_string(i + 1) + " is not a count");
    }
  };
  const std::string kind = parts.empty() ? "" : parts[0];
  if (kind == "extract" && parts.size() == 3) return ExtractMemMiB(static_cast<int>(number(2)), number(1));
  if (kind == "match" && parts.size() == 4)
    return MatchMemMiB(static_cast<int>(number(1)), static_cast<int>(number(2)), static_cast<int>(number(3)));
  if (kind == "pairs" && parts.size() == 3) return PairsMemMiB(static_cast<size_t>(number(1)), static_cast<int>(number(2)));
  if (kind == "job" && parts.size() == 2) return JobMemMiB(static_cast<size_t>(number(1)));
  throw InputError("--slurm-estimate " + spec +
                   ": expected extract:PIXELS:THREADS, match:BLOCK_IMAGES:FEATURES:THREADS, pairs:IMAGES:FEATURES "
                   "or job:KEYPOINTS");
}

const std::vector<MeasuredPeak>& MeasuredPeaks() {
  // bench/slurm_memory_estimates.sh (case names as it prints them); brighton_beach is
  // 3200x1800 = 5,760,000 pixels as SIFT sees it, boruszyn_kap 3200x2400 = 7,680,000; the
  // blocks are `psfm synth-block --images N --points-per-image P --seed 3`, planned with
  // --cluster-size 40 (P = 250) or 100 (P = 1500).
  static const std::vector<MeasuredPeak> table = {
      {"extract brighton_beach 2 images, 1 thread", "extract:5760000:1", 1392},
      {"extract brighton_beach 4 images, 2 threads", "extract:5760000:2", 2708},
      {"extract brighton_beach 8 images, 2 threads", "extract:5760000:2", 2695},
      {"extract boruszyn_kap 2 images, 1 thread", "extract:7680000:1", 1825},
      {"extract boruszyn_kap 4 images, 2 threads", "extract:7680000:2", 3279},
      {"extract brighton_beach 18 images, 2 threads", "extract:5760000:2", 2733},
      {"pairs brighton_beach 8 images", "pairs:8:8192", 68},
      {"pairs boruszyn_kap 4 images", "pairs:4:8192", 68},
      {"pairs brighton_beach 18 images", "pairs:18:8192", 78},
      {"match brighton_beach 4 images (6 pairs), 1 thread", "match:4:8192:1", 105},
      {"match brighton_beach 4 images (6 pairs), 2 threads", "match:4:8192:2", 121},
      {"match brighton_beach 8 images (28 pairs), 2 threads", "match:8:8192:2", 146},
      {"match boruszyn_kap 4 images (6 pairs), 1 thread", "match:4:8192:1", 123},
      {"match boruszyn_kap 4 images (6 pairs), 2 threads", "match:4:8192:2", 139},
      {"match brighton_beach 18 images (star: 17 pairs), 2 threads", "match:18:8192:2", 210},
      {"job block80 (P 250) wcds, 12 images", "job:3300", 67},
      {"job block80 (P 250) cluster_000, 35 images", "job:9625", 75},
      {"job block200 (P 250) cluster_000, 40 images", "job:11000", 78},
      {"job block400 (P 250) wcds, 54 images", "job:14850", 70},
      {"job block200 (P 1500) wcds, 16 images", "job:26400", 79},
      {"job block200 (P 1500) cluster_000, 81 images", "job:133650", 202},
      {"job block200 (P 1500) cluster_001, 70 images", "job:115500", 181},
      {"merge block80 (P 250), 4 jobs", "job:25300", 85},
      {"merge block200 (P 250), 7 jobs", "job:61050", 132},
      {"merge block200 (P 1500), 4 jobs", "job:348150", 382},
  };
  return table;
}

size_t ShardCount(int requested, size_t items, double seconds_per_item, int cpus, int max_running) {
  if (items == 0) return 1;
  if (requested > 0) return std::min(items, static_cast<size_t>(requested));
  const double work = static_cast<double>(items) * std::max(0.0, seconds_per_item);
  size_t n = static_cast<size_t>(std::ceil(work / (kTargetShardSeconds * std::max(1, cpus))));
  if (max_running > 0) n = std::max(n, static_cast<size_t>(max_running));
  return std::clamp<size_t>(n, 1, items);
}

double ExtractSecondsPerImage(long long pixels) {
  return kExtractSecondsPerMegapixel * static_cast<double>(pixels) / 1e6;
}

double MatchSecondsPerPair(int max_features) {
  const double f = max_features / 8192.0;
  return kMatchSecondsPerPair * f * f;
}

}  // namespace psfm::cli
