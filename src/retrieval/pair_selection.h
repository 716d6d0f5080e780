// Match-pair selection (paper section III-B, Algorithm 1 "TCNConstruction"): vocabulary-tree
// retrieval (each image indexed with its top-scale features, each image queries its top K),
// exhaustive pairs and sequential pairs. Every function returns pairs (id1 < id2), sorted and
// unique.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/fields.h"
#include "core/progress.h"
#include "core/types.h"
#include "features/database.h"
#include "features/pairs_io.h"
#include "retrieval/inverted_index.h"
#include "retrieval/vocab_tree.h"

namespace psfm {

// ImagePairList (features/pairs_io.h): std::vector<std::pair<image_t, image_t>>.

struct RetrievalOptions {
  int top_k = 100;          // images retrieved per query image (capped by N - 1), >= 1
  // Adaptive budget: of a query's top_k results, the first min_top_k are kept and the rest only
  // while their score rises above the query's floor (the median score over all other images) by
  // at least min_score_ratio x the best result's rise. 0: the paper's fixed top-K (every query
  // keeps top_k). See AdaptiveCut. The defaults (0.1, 10) recall 0.997 of the overlapping pairs
  // of a rendered 49-image survey with 419 of its 1,176 pairs (tests/retrieval/pair_selection_test).
  double min_score_ratio = 0.1;
  int min_top_k = 10;       // results kept whatever their score (capped by top_k), >= 1
  int num_features = 1500;  // largest-scale features per image used for indexing and querying, >= 1
  int num_threads = -1;     // quantisation threads; <= 0 means all cores
  void Check() const;       // throws InputError naming the bad field
};

// The field list (core/fields.h): the CLI flags (tools/field_flags.h), round-trip test.
PSFM_VISIT_FIELDS(RetrievalOptions) {
  PSFM_FIELD(top_k);
  PSFM_FIELD(min_score_ratio);
  PSFM_FIELD(min_top_k);
  PSFM_FIELD(num_features);
  PSFM_FIELD(num_threads);
}

// Training of a tree on the dataset's own descriptors when no tree is given.
struct AutoTreeOptions {
  VocabTreeOptions tree;                  // branching, iterations, seed; depth is the maximum depth
  size_t max_descriptors = 500000;        // descriptors sampled for training (uniformly, seeded), >= 1
  double min_descriptors_per_word = 5;    // depth is reduced until words <= samples / this, > 0
                                          // (5: 1e4 words for 50 images x 1500, 1e5 from 5e5 samples;
                                          // 20 lost a fifth of the overlapping pairs of a rendered survey)
  bool adapt_depth = true;                // false: keep tree.depth whatever the sample size
  void Check() const;
};

// The field list (core/fields.h): the CLI flags (tools/field_flags.h), round-trip test.
PSFM_VISIT_FIELDS(AutoTreeOptions) {
  PSFM_FIELD(tree);
  PSFM_FIELD(max_descriptors);
  PSFM_FIELD(min_descriptors_per_word);
  PSFM_FIELD(adapt_depth);
}

// The `num_features` rows of `descriptors` with the largest Keypoint::scale (ties: lower row
// first), in that order. Keypoints and descriptors must have the same length.
Descriptors SelectTopScaleFeatures(const std::vector<Keypoint>& keypoints, const Descriptors& descriptors,
                                   int num_features);

// Depth for an automatically trained tree: the largest d <= max_depth with branching^d <=
// num_samples / min_descriptors_per_word, at least 1.
int AutoTreeDepth(size_t num_samples, const AutoTreeOptions& options);

// How many of a query's results (sorted by score, best first) the adaptive rule keeps: all of
// them when min_score_ratio is 0, else the first min_top_k and after them those scoring at least
// floor_score + min_score_ratio x (best - floor_score).
size_t AdaptiveCut(const std::vector<RetrievalResult>& results, double floor_score, const RetrievalOptions& options);

// Pure retrieval kernel: indexes every image (descriptors already selected) and lets each query
// its top K (K capped by N - 1; when K >= N - 1 and the budget is fixed every pair is
// returned), cut by the adaptive rule of RetrievalOptions. Deterministic.
ImagePairList RetrievalPairs(const VocabTree& tree, const std::vector<image_t>& image_ids,
                             const std::vector<Descriptors>& descriptors, const RetrievalOptions& options,
                             const ProgressCallback& progress = {});

// Trains a tree on a seeded uniform sample of the given descriptor sets (pooled).
VocabTree TrainTreeOnSample(const std::vector<Descriptors>& descriptors, const AutoTreeOptions& options,
                            const ProgressCallback& progress = {});

struct RetrievalReport {
  ImagePairList pairs;
  size_t num_images = 0;
  bool trained_tree = false;  // true when the tree was trained on the dataset itself
  size_t num_words = 0;       // words of the tree used
  double seconds = 0;         // wall time of the whole selection
};

// Database driver: reads keypoints/descriptors of every image, keeps the top-scale features,
// trains a tree when `tree` is null, and runs RetrievalPairs. Images without features are
// skipped (they get no pairs).
RetrievalReport SelectRetrievalPairs(const Database& database, const VocabTree* tree,
                                     const RetrievalOptions& options, const AutoTreeOptions& auto_tree,
                                     const ProgressCallback& progress = {});

// All pairs of distinct images.
ImagePairList ExhaustivePairs(const std::vector<image_t>& image_ids);

// Sequential pairs: images ordered by name (then id); each image paired with the next
// `overlap` images in that order (overlap >= 1).
ImagePairList SequentialPairs(const std::vector<ImageRecord>& images, int overlap);

// Sorts, orients (id1 < id2) and removes duplicates and self-pairs.
void NormalizePairs(ImagePairList* pairs);

}  // namespace psfm
