#include "retrieval/vocab_tree.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <fstream>
#include <numeric>

#include "core/check.h"
#include "core/random.h"
#include "core/thread_pool.h"
#include "retrieval/kmeans.h"

namespace psfm {
namespace {

constexpr char kMagic[8] = {'P', 'S', 'F', 'M', 'V', 'O', 'C', 'T'};

struct PendingNode {
  int32_t node = 0;
  int level = 0;  // root = 0
  std::vector<uint32_t> indices;
};

[[noreturn]] void FileError(const std::string& path, const std::string& what) {
  throw InputError("vocabulary tree file '" + path + "': " + what);
}

template <typename T>
void WriteRaw(std::ofstream& out, const T* data, size_t count) {
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(sizeof(T) * count));
}

template <typename T>
void ReadRaw(std::ifstream& in, const std::string& path, T* data, size_t count) {
  in.read(reinterpret_cast<char*>(data), static_cast<std::streamsize>(sizeof(T) * count));
  if (!in || static_cast<size_t>(in.gcount()) != sizeof(T) * count) FileError(path, "truncated file");
}

}  // namespace

void VocabTreeOptions::Check() const {
  if (branching < 2) throw InputError("VocabTreeOptions.branching must be >= 2");
  if (depth < 1) throw InputError("VocabTreeOptions.depth must be >= 1");
  if (std::pow(static_cast<double>(branching), depth) > 1e9) {
    throw InputError("VocabTreeOptions.branching ^ VocabTreeOptions.depth must be <= 1e9 words");
  }
  if (max_iterations < 1) throw InputError("VocabTreeOptions.max_iterations must be >= 1");
  if (!(convergence_tol >= 0)) throw InputError("VocabTreeOptions.convergence_tol must be >= 0");
}

FloatDescriptors ToFloatDescriptors(const Descriptors& descriptors) { return descriptors.cast<float>(); }

VocabTree VocabTree::Train(const FloatDescriptors& descriptors, const VocabTreeOptions& options,
                           const ProgressCallback& progress) {
  options.Check();
  PSFM_CHECK_MSG(descriptors.rows() > 0, "vocabulary tree training needs descriptors");
  VocabTree tree;
  tree.branching_ = options.branching;
  tree.depth_ = options.depth;
  const size_t n = static_cast<size_t>(descriptors.rows());
  std::vector<Eigen::Matrix<float, 1, 128>> centroids;
  centroids.push_back(descriptors.colwise().mean());
  tree.nodes_.emplace_back();
  std::deque<PendingNode> queue;  // breadth first: children of a node are contiguous
  queue.push_back({0, 0, std::vector<uint32_t>(n)});
  std::iota(queue.front().indices.begin(), queue.front().indices.end(), 0u);
  const size_t total_work = n * static_cast<size_t>(options.depth);
  size_t work_done = 0;
  int32_t num_words = 0;
  while (!queue.empty()) {
    PendingNode pending = std::move(queue.front());
    queue.pop_front();
    const size_t count = pending.indices.size();
    bool leaf = pending.level >= options.depth || count < static_cast<size_t>(options.branching);
    KMeansResult km;
    if (!leaf) {
      KMeansOptions kmo;
      kmo.num_clusters = options.branching;
      kmo.max_iterations = options.max_iterations;
      kmo.convergence_tol = options.convergence_tol;
      kmo.seed = DeriveSeed(options.seed, static_cast<uint64_t>(pending.node));
      kmo.num_threads = options.num_threads;
      km = KMeans(descriptors, pending.indices, kmo);
      int non_empty = 0;
      for (int s : km.sizes) non_empty += s > 0 ? 1 : 0;
      leaf = non_empty < 2;  // identical descriptors: nothing to split
    }
    if (leaf) {
      tree.nodes_[pending.node].word_id = num_words++;
      work_done += count * static_cast<size_t>(options.depth - std::min(pending.level, options.depth));
      ReportProgress(progress, "Vocab tree", work_done, total_work);
      continue;
    }
    const int k = static_cast<int>(km.centroids.rows());
    std::vector<int32_t> child_of_cluster(k, -1);
    tree.nodes_[pending.node].first_child = static_cast<int32_t>(tree.nodes_.size());
    for (int c = 0; c < k; ++c) {
      if (km.sizes[c] == 0) continue;
      child_of_cluster[c] = static_cast<int32_t>(tree.nodes_.size());
      tree.nodes_.emplace_back();
      centroids.push_back(km.centroids.row(c));
      ++tree.nodes_[pending.node].num_children;
    }
    std::vector<std::vector<uint32_t>> parts(k);
    for (size_t i = 0; i < count; ++i) parts[km.assignment[i]].push_back(pending.indices[i]);
    for (int c = 0; c < k; ++c) {
      if (child_of_cluster[c] >= 0) queue.push_back({child_of_cluster[c], pending.level + 1, std::move(parts[c])});
    }
    work_done += count;
    ReportProgress(progress, "Vocab tree", work_done, total_work);
  }
  tree.centroids_.resize(static_cast<Eigen::Index>(centroids.size()), 128);
  for (size_t i = 0; i < centroids.size(); ++i) tree.centroids_.row(static_cast<Eigen::Index>(i)) = centroids[i];
  tree.idf_.assign(static_cast<size_t>(num_words), 1.0);
  return tree;
}

std::vector<double> InverseDocumentFrequencies(size_t num_words, const std::vector<std::vector<word_t>>& image_words) {
  std::vector<int> images_with_word(num_words, 0);
  std::vector<word_t> unique;
  for (const auto& words : image_words) {
    unique = words;
    std::sort(unique.begin(), unique.end());
    unique.erase(std::unique(unique.begin(), unique.end()), unique.end());
    for (word_t w : unique) {
      PSFM_CHECK_MSG(w < num_words, "word id " << w << " outside the vocabulary");
      ++images_with_word[w];
    }
  }
  std::vector<double> idf(num_words, 0.0);
  const double n = static_cast<double>(image_words.size());
  for (size_t w = 0; w < num_words; ++w) {
    if (images_with_word[w] > 0) idf[w] = std::log(n / images_with_word[w]);
  }
  return idf;
}

void VocabTree::ComputeIdf(const std::vector<std::vector<word_t>>& image_words) {
  idf_ = InverseDocumentFrequencies(idf_.size(), image_words);
}

word_t VocabTree::Quantize(const float* descriptor) const {
  PSFM_CHECK_MSG(!nodes_.empty(), "quantizing with an empty vocabulary tree");
  int32_t node = 0;
  while (nodes_[node].first_child >= 0) {
    const int begin = nodes_[node].first_child;
    node = NearestCentroid(centroids_, begin, begin + nodes_[node].num_children, descriptor);
  }
  return static_cast<word_t>(nodes_[node].word_id);
}

std::vector<word_t> VocabTree::Quantize(const FloatDescriptors& descriptors) const {
  std::vector<word_t> words(static_cast<size_t>(descriptors.rows()));
  for (Eigen::Index i = 0; i < descriptors.rows(); ++i) words[i] = Quantize(descriptors.row(i).data());
  return words;
}

std::vector<word_t> VocabTree::Quantize(const Descriptors& descriptors) const {
  return Quantize(ToFloatDescriptors(descriptors));
}

void VocabTree::Write(const std::string& path) const {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw InputError("cannot write vocabulary tree file '" + path + "'");
  const uint32_t header[3] = {kFileVersion, static_cast<uint32_t>(branching_), static_cast<uint32_t>(depth_)};
  out.write(kMagic, sizeof(kMagic));
  WriteRaw(out, header, 3);
  const uint64_t num_nodes = nodes_.size();
  WriteRaw(out, &num_nodes, 1);
  for (const VocabTreeNode& node : nodes_) {
    const int32_t fields[3] = {node.first_child, node.num_children, node.word_id};
    WriteRaw(out, fields, 3);
  }
  WriteRaw(out, centroids_.data(), static_cast<size_t>(centroids_.size()));
  const uint64_t num_words = idf_.size();
  WriteRaw(out, &num_words, 1);
  WriteRaw(out, idf_.data(), idf_.size());
  out.flush();
  if (!out) throw InputError("error while writing vocabulary tree file '" + path + "'");
}

VocabTree VocabTree::Read(const std::string& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) FileError(path, "cannot open");
  const uint64_t file_size = static_cast<uint64_t>(in.tellg());
  in.seekg(0);
  char magic[8];
  ReadRaw(in, path, magic, 8);
  if (!std::equal(magic, magic + 8, kMagic)) FileError(path, "not a psfm vocabulary tree (bad magic)");
  uint32_t header[3];
  ReadRaw(in, path, header, 3);
  if (header[0] != kFileVersion) {
    FileError(path, "unsupported version " + std::to_string(header[0]) + " (expected " +
                        std::to_string(kFileVersion) + ")");
  }
  VocabTree tree;
  tree.branching_ = static_cast<int>(header[1]);
  tree.depth_ = static_cast<int>(header[2]);
  uint64_t num_nodes = 0;
  ReadRaw(in, path, &num_nodes, 1);
  const uint64_t node_bytes = 3 * sizeof(int32_t) + 128 * sizeof(float);
  const uint64_t header_bytes = 8 + 3 * sizeof(uint32_t) + sizeof(uint64_t);
  if (num_nodes == 0 || num_nodes > (file_size - header_bytes) / node_bytes) FileError(path, "truncated file");
  tree.nodes_.resize(num_nodes);
  for (VocabTreeNode& node : tree.nodes_) {
    int32_t fields[3];
    ReadRaw(in, path, fields, 3);
    node = {fields[0], fields[1], fields[2]};
  }
  tree.centroids_.resize(static_cast<Eigen::Index>(num_nodes), 128);
  ReadRaw(in, path, tree.centroids_.data(), static_cast<size_t>(tree.centroids_.size()));
  uint64_t num_words = 0;
  ReadRaw(in, path, &num_words, 1);
  if (num_words > num_nodes) FileError(path, "more words than nodes");
  tree.idf_.resize(num_words);
  ReadRaw(in, path, tree.idf_.data(), num_words);
  if (in.peek() != std::char_traits<char>::eof()) FileError(path, "trailing bytes after the tree");
  tree.Validate(path);
  return tree;
}

void VocabTree::Validate(const std::string& path) const {
  if (branching_ < 2 || depth_ < 1) FileError(path, "invalid branching/depth");
  const int32_t num_nodes = static_cast<int32_t>(nodes_.size());
  std::vector<int> parents(nodes_.size(), 0);
  std::vector<int> word_seen(idf_.size(), 0);
  for (int32_t i = 0; i < num_nodes; ++i) {
    const VocabTreeNode& node = nodes_[i];
    if (node.first_child < 0) {
      if (node.word_id < 0 || static_cast<size_t>(node.word_id) >= idf_.size()) FileError(path, "bad word id");
      ++word_seen[node.word_id];
      continue;
    }
    if (node.word_id != -1 || node.num_children < 1 || node.num_children > branching_ ||
        node.first_child <= i || node.first_child > num_nodes - node.num_children) {
      FileError(path, "inconsistent node " + std::to_string(i));
    }
    for (int32_t c = 0; c < node.num_children; ++c) ++parents[node.first_child + c];
  }
  for (int32_t i = 1; i < num_nodes; ++i) {
    if (parents[i] != 1) FileError(path, "node " + std::to_string(i) + " does not have exactly one parent");
  }
  for (int seen : word_seen) {
    if (seen != 1) FileError(path, "word ids are not a permutation of the leaves");
  }
  if (!centroids_.allFinite()) FileError(path, "non-finite centroid");
  for (double v : idf_) {
    if (!std::isfinite(v) || v < 0) FileError(path, "invalid idf weight");
  }
}

}  // namespace psfm
