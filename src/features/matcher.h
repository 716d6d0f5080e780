// Putative feature matching and the matching + verification stage. Two nearest-neighbour
// engines: exact search as a blocked matrix product (nearest_neighbors.h, the default: on real
// 10,000-feature images it is faster than FLANN, hnswlib and FAISS and has recall 1, see
// bench/matcher_engines_bench.cc)
// and randomized k-d trees (FLANN adapter: OpenCV's cvflann, see matcher.cc).
//
// Descriptor distance: L2 on RootSIFT, i.e. the Hellinger distance on the original SIFT
// histograms (the L1-based similarity of the paper). Descriptors are the uint8 RootSIFT of
// sift.h (rows of L2 norm ~512); distances in options are for unit-norm rows (uint8 / 512).
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "core/fields.h"
#include "core/progress.h"
#include "features/database.h"
#include "features/nearest_neighbors.h"
#include "geometry/two_view.h"

namespace psfm {

enum class MatcherEngine { kExact, kFlann };

// "exact" / "flann" (command-line names); ParseMatcherEngine throws InputError for other names.
const char* MatcherEngineName(MatcherEngine engine);
MatcherEngine ParseMatcherEngine(const std::string& name);
constexpr int EnumCount(MatcherEngine) { return 2; }  // values are 0 .. count - 1 (JSON range check)

struct FeatureMatchingOptions {
  MatcherEngine engine = MatcherEngine::kExact;  // nearest-neighbour search
  double max_ratio = 0.8;     // Lowe ratio test: nearest / second nearest distance < max_ratio
  double max_distance = 0.7;  // nearest-neighbour L2 distance between unit-norm descriptors
  bool cross_check = true;    // keep a match only if it is also the best match the other way
  int num_trees = 4;          // kFlann: randomized k-d trees (4..8)
  int num_checks = 128;       // kFlann: leaves visited per query (accuracy vs speed)
  uint64_t seed = 0;          // kFlann: seeds the randomized trees (per image stream)
  void Check() const;         // throws InputError naming the bad field
};

// The field list (core/fields.h): the CLI flags (tools/field_flags.h), round-trip test.
PSFM_VISIT_FIELDS(FeatureMatchingOptions) {
  PSFM_FIELD(engine);
  PSFM_FIELD(max_ratio);
  PSFM_FIELD(max_distance);
  PSFM_FIELD(cross_check);
  PSFM_FIELD(num_trees);
  PSFM_FIELD(num_checks);
  PSFM_FIELD(seed);
}

// One image's descriptors prepared for matching: float rows and their squared norms, plus a
// randomized k-d tree forest for kFlann. Building is deterministic for (options.seed, stream);
// searching is thread-safe.
class FeatureIndex {
 public:
  FeatureIndex(const Descriptors& descriptors, const FeatureMatchingOptions& options, uint64_t stream);
  ~FeatureIndex();
  FeatureIndex(const FeatureIndex&) = delete;
  FeatureIndex& operator=(const FeatureIndex&) = delete;

  size_t size() const;
  const FloatDescriptors& descriptors() const;
  const Eigen::VectorXf& squared_norms() const;
  bool has_tree() const;
  // Two nearest neighbours of every row of `query`: (*indices)[2 i + k], squared L2 distance in
  // uint8 units (*squared_distances)[2 i + k]. Requires size() >= 2. Approximate (FLANN) with a
  // tree, exact without.
  void SearchTwoNearest(const FloatDescriptors& query, int num_checks, std::vector<int>* indices,
                        std::vector<float>* squared_distances) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Ratio-tested (and, with cross_check, mutual) matches of image 1's features to image 2's.
// Sorted by idx1. Fewer than two features on either side -> no matches.
std::vector<FeatureMatch> MatchFeatures(const FeatureIndex& index1, const FeatureIndex& index2,
                                        const FeatureMatchingOptions& options);
// Convenience: builds both indices (streams 1 and 2) and matches.
std::vector<FeatureMatch> MatchDescriptors(const Descriptors& descriptors1, const Descriptors& descriptors2,
                                           const FeatureMatchingOptions& options);

// ---------------------------------------------------------------------------------------------
// The matching stage over a list of pairs (match_and_verify.cc).
// ---------------------------------------------------------------------------------------------

struct MatchingOptions {
  FeatureMatchingOptions matching;
  TwoViewOptions verification;     // thresholds of VerifyTwoView (max_error_px, min_num_inliers, ...)
  int num_threads = 0;             // worker threads; <= 0 means all cores
  // Guided matching (guided_matching.h): after verification, re-match the pair's features
  // among the candidates the verified geometry allows (epipolar band / homography transfer
  // within verification.max_error_px), with the same ratio, distance and cross-check tests;
  // the stored inliers are those matches (raw matches stay the putative ones). Off by default
  // since session 11: the band comes from the geometry verified with the prior camera and the
  // ratio test runs among the band's candidates only, and on a rendered survey 5.5% of the
  // inliers were then more than 2 px off the true geometry (0.3% without); with the true camera
  // fixed, psfm's mapper placed the cameras at 0.242 GSD RMSE against 0.044 GSD without it.
  bool guided_matching = false;
  int max_images_per_block = 50;   // images whose descriptors and k-d trees are in memory at
                                   // once (~6 MB each at 8192 features); pairs are processed
                                   // in blocks and each block is committed in one transaction
  void Check() const;              // throws InputError naming the bad field
};

// The field list (core/fields.h): the CLI flags (tools/field_flags.h), round-trip test.
PSFM_VISIT_FIELDS(MatchingOptions) {
  PSFM_FIELD(matching);
  PSFM_FIELD(verification);
  PSFM_FIELD(num_threads);
  PSFM_FIELD(guided_matching);
  PSFM_FIELD(max_images_per_block);
}

struct MatchingSummary {
  size_t num_pairs_requested = 0;  // distinct pairs in the input
  size_t num_pairs_skipped = 0;    // already verified in the database (resume)
  size_t num_pairs_matched = 0;    // putative matching run in this call
  size_t num_pairs_verified = 0;   // of the processed pairs: a geometry with >= min_num_inliers
  size_t num_matches = 0;          // putative matches of the processed pairs
  size_t num_inliers = 0;          // verified inliers of the processed pairs
  double seconds = 0;              // wall time
  double matching_seconds = 0;     // thread-seconds in putative matching (index builds included)
  double verification_seconds = 0; // thread-seconds in geometric verification (guided matching included)
  double guided_seconds = 0;       // of verification_seconds: thread-seconds in guided matching
  size_t peak_memory_bytes = 0;    // PeakMemoryBytes() at the end (since the caller's last
                                   // ResetPeakMemory(), e.g. per stage)
};

// Matches every pair (order within a pair and duplicates do not matter), verifies it with
// VerifyTwoView (known intrinsics from the database cameras; per-pair RANSAC seed
// DeriveSeed(verification.seed, pair_id)), and stores raw matches and the two-view geometry
// (config, inliers, F/E/H). Pairs with a two-view geometry already stored are skipped; pairs
// with stored raw matches only are verified from them. Results do not depend on num_threads.
// Throws InputError for a pair naming an image id not in the database or an image twice.
// progress: stage "match", (pairs processed, pairs to process).
MatchingSummary MatchAndVerifyPairs(Database* database, const std::vector<std::pair<image_t, image_t>>& pairs,
                                    const MatchingOptions& options, const ProgressCallback& progress = {});

// MatchAndVerifyPairs in two halves, for a cluster that matches shards of the pairs on many
// nodes from a read-only database and writes the results once (the Slurm executor).
struct VerifiedPair {
  image_t id1 = kInvalidImageId, id2 = kInvalidImageId;  // id1 < id2
  bool matched = true;  // true: putative matching ran (matches are new and stored); false: the
                        // raw matches were already in the database
  std::vector<FeatureMatch> matches;
  TwoViewGeometryRecord geometry;
};
// Receives each block of processed pairs (in (id1, id2) order); may move from them.
using VerifiedPairSink = std::function<void(std::vector<VerifiedPair>* block)>;
// The same computation as MatchAndVerifyPairs, reading only the database; each block of
// results goes to `sink` instead of the database.
MatchingSummary MatchAndVerifyPairs(const Database& database, const std::vector<std::pair<image_t, image_t>>& pairs,
                                    const MatchingOptions& options, const VerifiedPairSink& sink,
                                    const ProgressCallback& progress = {});
// Writes what MatchAndVerifyPairs would have written for these pairs (raw matches of the
// matched ones, every two-view geometry), in one transaction.
void WriteVerifiedPairs(Database* database, const std::vector<VerifiedPair>& pairs);

// All pairs (i < j) of the database's images, in id order (for small sets).
std::vector<std::pair<image_t, image_t>> ExhaustivePairs(const Database& database);

}  // namespace psfm
