// Bag-of-words vectors, the Nister-Stewenius L1 score and an inverted file for top-K image
// retrieval (paper section III-B; Nister & Stewenius 2006, section 4).
//   q_w = tf_w * idf_w / sum_v |tf_v * idf_v|          (TF-IDF, L1-normalised)
//   score(q, d) = 2 - |q - d|_1 = sum_{w in q and d} (|q_w| + |d_w| - |q_w - d_w|)   in [0, 2]
// The sparse form visits only the words the two vectors share, i.e. the inverted file's lists.
#pragma once

#include <cstddef>
#include <unordered_map>
#include <utility>
#include <vector>

#include "core/fields.h"
#include "core/types.h"
#include "retrieval/vocab_tree.h"

namespace psfm {

// Sparse vector sorted by word id, without zero entries.
using BowVector = std::vector<std::pair<word_t, double>>;

// TF-IDF vector of an image from its quantised words (repetitions count as term frequency),
// L1-normalised; words with idf 0 are dropped. Empty when no word has a positive weight.
BowVector MakeBowVector(const std::vector<word_t>& words, const std::vector<double>& idf);

// 2 - |q - d|_1 via the sparse formula above. For L1-normalised q and d this is in [0, 2]
// (2 = identical vectors, 0 = no shared word).
double L1Score(const BowVector& q, const BowVector& d);

struct RetrievalResult {
  image_t image_id = kInvalidImageId;
  double score = 0;  // Nister-Stewenius L1 score, [0, 2]
};

struct InvertedIndexOptions {
  // When true, Finalize() recomputes idf = ln(N / N_w) over the indexed images (the dataset's
  // own statistics); when false the tree's stored idf is used.
  bool idf_from_index = true;
};

// The field list (core/fields.h): round-trip test.
PSFM_VISIT_FIELDS(InvertedIndexOptions) {
  PSFM_FIELD(idf_from_index);
}

// Inverted file: per word, the (image, weight) postings of the indexed images.
// Usage: Add() every image, Finalize() once, then Query() (thread-safe after Finalize()).
class InvertedIndex {
 public:
  InvertedIndex(const VocabTree& tree, const InvertedIndexOptions& options = {});

  // Indexes an image by its quantised words. Image ids must be unique; Add after Finalize is an error.
  void Add(image_t image_id, std::vector<word_t> words);
  void Finalize();

  // The top `k` indexed images by score for a query given by its words (weighted with the
  // index's idf), excluding `exclude` (e.g. the query itself). Sorted by score descending, then
  // image id ascending; images sharing no word with the query are never returned.
  std::vector<RetrievalResult> Query(const std::vector<word_t>& words, size_t k,
                                     image_t exclude = kInvalidImageId) const;
  // Same, with the stored vector of an indexed image as the query (the image itself excluded).
  std::vector<RetrievalResult> QueryIndexed(image_t image_id, size_t k) const;

  size_t NumImages() const { return image_ids_.size(); }
  const std::vector<double>& idf() const { return idf_; }
  // TF-IDF vector of an indexed image (valid after Finalize()).
  const BowVector& Vector(image_t image_id) const;

 private:
  std::vector<RetrievalResult> QueryVector(const BowVector& q, size_t k, image_t exclude) const;

  const VocabTree& tree_;
  InvertedIndexOptions options_;
  bool finalized_ = false;
  std::vector<image_t> image_ids_;                 // slot -> image id
  std::unordered_map<image_t, uint32_t> slot_of_;  // image id -> slot
  std::vector<std::vector<word_t>> image_words_;   // slot -> words (freed by Finalize)
  std::vector<BowVector> vectors_;                 // slot -> TF-IDF vector
  std::vector<double> idf_;
  std::vector<std::vector<std::pair<uint32_t, double>>> postings_;  // word -> (slot, weight)
};

}  // namespace psfm
