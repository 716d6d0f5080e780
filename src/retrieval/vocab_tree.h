// Vocabulary tree (Nister & Stewenius 2006; paper section III-B): hierarchical k-means on
// RootSIFT descriptors (uint8 x 128, features/database.h), quantisation by descending the tree,
// inverse document frequencies per leaf word, and a versioned binary file.
//
// File layout (little-endian, written and read by this file only):
//   char[8] "PSFMVOCT" | uint32 version (=1) | uint32 branching | uint32 depth |
//   uint64 num_nodes | num_nodes x {int32 first_child, int32 num_children, int32 word_id} |
//   num_nodes x 128 float32 centroids | uint64 num_words | num_words x float64 idf
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/fields.h"
#include "core/progress.h"
#include "features/database.h"

namespace psfm {

using word_t = uint32_t;  // index of a leaf ("visual word") of a vocabulary tree
constexpr word_t kInvalidWordId = 0xFFFFFFFFu;

using FloatDescriptors = Eigen::Matrix<float, Eigen::Dynamic, 128, Eigen::RowMajor>;

struct VocabTreeOptions {
  int branching = 10;        // children per node (k of the k-means), >= 2
  int depth = 5;             // levels below the root, >= 1 (branching^depth words at most: 1e5 by default)
  int max_iterations = 12;   // Lloyd iterations per k-means, >= 1
  double convergence_tol = 1e-4;  // stop k-means when the centroid shift (descriptor units, L2) falls below, >= 0
  uint64_t seed = 1;         // k-means++ seeds are drawn from (seed, node index) streams
  int num_threads = -1;      // assignment threads; <= 0 means all cores
  void Check() const;        // throws InputError naming the bad field
};

// The field list (core/fields.h): the CLI flags (tools/field_flags.h), round-trip test.
PSFM_VISIT_FIELDS(VocabTreeOptions) {
  PSFM_FIELD(branching);
  PSFM_FIELD(depth);
  PSFM_FIELD(max_iterations);
  PSFM_FIELD(convergence_tol);
  PSFM_FIELD(seed);
  PSFM_FIELD(num_threads);
}

struct VocabTreeNode {
  int32_t first_child = -1;   // index of the first child in VocabTree::nodes(), -1 for a leaf
  int32_t num_children = 0;   // children are contiguous: [first_child, first_child + num_children)
  int32_t word_id = -1;       // leaf word id, -1 for an internal node
};

class VocabTree {
 public:
  VocabTree() = default;

  // Trains the tree by hierarchical k-means on `descriptors` (rows of one pooled sample). A node
  // with fewer than `branching` descriptors, or at the last level, becomes a leaf word.
  // Requires at least one descriptor. Deterministic for a given seed, whatever num_threads.
  static VocabTree Train(const FloatDescriptors& descriptors, const VocabTreeOptions& options,
                         const ProgressCallback& progress = {});

  // Sets idf(w) = ln(N / N_w) from `image_words` (the quantised words of each of N images),
  // N_w = number of images containing word w; a word in no image gets idf 0 (Nister-Stewenius
  // section 4). Train() leaves idf = 1 for every word until this is called.
  void ComputeIdf(const std::vector<std::vector<word_t>>& image_words);

  // Leaf word of one descriptor: descends from the root choosing the nearest child centroid (L2).
  word_t Quantize(const float* descriptor) const;
  std::vector<word_t> Quantize(const FloatDescriptors& descriptors) const;
  std::vector<word_t> Quantize(const Descriptors& descriptors) const;

  size_t NumWords() const { return idf_.size(); }
  size_t NumNodes() const { return nodes_.size(); }
  bool Empty() const { return nodes_.empty(); }
  int branching() const { return branching_; }
  int depth() const { return depth_; }
  const std::vector<VocabTreeNode>& nodes() const { return nodes_; }
  const FloatDescriptors& centroids() const { return centroids_; }
  const std::vector<double>& idf() const { return idf_; }

  // Binary file I/O (layout above). Write throws InputError if the file cannot be written;
  // Read throws InputError naming the file when it is missing, not a tree, of another
  // version, truncated, has trailing bytes, or is structurally inconsistent.
  void Write(const std::string& path) const;
  static VocabTree Read(const std::string& path);

  static constexpr uint32_t kFileVersion = 1;

 private:
  int branching_ = 0;
  int depth_ = 0;
  std::vector<VocabTreeNode> nodes_;  // nodes_[0] is the root
  FloatDescriptors centroids_;        // one row per node (the root's row is the sample mean)
  std::vector<double> idf_;           // per word

  void Validate(const std::string& path) const;
};

// idf_w = ln(N / N_w) over N images given by their words (N_w = images containing w; 0 when
// N_w = 0). Every word id must be < num_words.
std::vector<double> InverseDocumentFrequencies(size_t num_words, const std::vector<std::vector<word_t>>& image_words);

// RootSIFT uint8 rows as floats (no rescaling: the tree works in the stored units).
FloatDescriptors ToFloatDescriptors(const Descriptors& descriptors);

}  // namespace psfm
