#include "retrieval/pair_selection.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <numeric>
#include <unordered_set>

#include "core/check.h"
#include "core/random.h"
#include "core/thread_pool.h"
#include "core/timer.h"
#include "retrieval/inverted_index.h"

namespace psfm {

void RetrievalOptions::Check() const {
  if (top_k < 1) throw InputError("RetrievalOptions.top_k must be >= 1");
  if (num_features < 1) throw InputError("RetrievalOptions.num_features must be >= 1");
  if (!(min_score_ratio >= 0 && min_score_ratio <= 1))
    throw InputError("RetrievalOptions.min_score_ratio must be in [0, 1]");
  if (min_top_k < 1) throw InputError("RetrievalOptions.min_top_k must be >= 1");
}

size_t AdaptiveCut(const std::vector<RetrievalResult>& results, double floor_score, const RetrievalOptions& options) {
  if (options.min_score_ratio <= 0 || results.empty()) return results.size();
  const double cut = floor_score + options.min_score_ratio * (results.front().score - floor_score);
  size_t keep = std::min(results.size(), static_cast<size_t>(options.min_top_k));
  while (keep < results.size() && results[keep].score >= cut) ++keep;
  return keep;
}
void AutoTreeOptions::Check() const {
  tree.Check();
  if (max_descriptors < 1) throw InputError("AutoTreeOptions.max_descriptors must be >= 1");
  if (!(min_descriptors_per_word > 0)) throw InputError("AutoTreeOptions.min_descriptors_per_word must be > 0");
}

Descriptors SelectTopScaleFeatures(const std::vector<Keypoint>& keypoints, const Descriptors& descriptors,
                                   int num_features) {
  PSFM_CHECK_MSG(keypoints.size() == static_cast<size_t>(descriptors.rows()),
                 keypoints.size() << " keypoints but " << descriptors.rows() << " descriptors");
  std::vector<int> order(keypoints.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return keypoints[a].scale > keypoints[b].scale; });
  const size_t keep = std::min(order.size(), static_cast<size_t>(std::max(num_features, 0)));
  Descriptors selected(static_cast<Eigen::Index>(keep), 128);
  for (size_t i = 0; i < keep; ++i) selected.row(static_cast<Eigen::Index>(i)) = descriptors.row(order[i]);
  return selected;
}

int AutoTreeDepth(size_t num_samples, const AutoTreeOptions& options) {
  const double max_words = static_cast<double>(num_samples) / options.min_descriptors_per_word;
  int depth = 1;
  while (depth < options.tree.depth && std::pow(options.tree.branching, depth + 1) <= max_words) ++depth;
  return depth;
}

void NormalizePairs(ImagePairList* pairs) {
  for (auto& p : *pairs) {
    if (p.first > p.second) std::swap(p.first, p.second);
  }
  pairs->erase(std::remove_if(pairs->begin(), pairs->end(), [](const auto& p) { return p.first == p.second; }),
               pairs->end());
  std::sort(pairs->begin(), pairs->end());
  pairs->erase(std::unique(pairs->begin(), pairs->end()), pairs->end());
}

ImagePairList ExhaustivePairs(const std::vector<image_t>& image_ids) {
  std::vector<image_t> ids = image_ids;
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  ImagePairList pairs;
  pairs.reserve(ids.size() * (ids.size() > 0 ? ids.size() - 1 : 0) / 2);
  for (size_t i = 0; i < ids.size(); ++i) {
    for (size_t j = i + 1; j < ids.size(); ++j) pairs.emplace_back(ids[i], ids[j]);
  }
  return pairs;
}

ImagePairList SequentialPairs(const std::vector<ImageRecord>& images, int overlap) {
  if (overlap < 1) throw InputError("sequential pairs option overlap must be >= 1");
  std::vector<const ImageRecord*> order;
  for (const ImageRecord& image : images) order.push_back(&image);
  std::sort(order.begin(), order.end(), [](const ImageRecord* a, const ImageRecord* b) {
    return a->name != b->name ? a->name < b->name : a->image_id < b->image_id;
  });
  ImagePairList pairs;
  for (size_t i = 0; i < order.size(); ++i) {
    for (size_t j = i + 1; j < order.size() && j <= i + static_cast<size_t>(overlap); ++j) {
      pairs.emplace_back(order[i]->image_id, order[j]->image_id);
    }
  }
  NormalizePairs(&pairs);
  return pairs;
}

ImagePairList RetrievalPairs(const VocabTree& tree, const std::vector<image_t>& image_ids,
                             const std::vector<Descriptors>& descriptors, const RetrievalOptions& options,
                             const ProgressCallback& progress) {
  options.Check();
  PSFM_CHECK(image_ids.size() == descriptors.size());
  const size_t n = image_ids.size();
  if (n < 2) return {};
  if (static_cast<size_t>(options.top_k) >= n - 1 && options.min_score_ratio <= 0) return ExhaustivePairs(image_ids);
  std::vector<std::vector<word_t>> words(n);
  std::atomic<size_t> done{0};
  ParallelFor(0, n, options.num_threads, [&](size_t i) {
    const Eigen::Index rows = std::min<Eigen::Index>(descriptors[i].rows(), options.num_features);
    words[i] = tree.Quantize(ToFloatDescriptors(descriptors[i].topRows(rows)));
    ReportProgress(progress, "Quantize", ++done, n);
  });
  InvertedIndex index(tree);
  for (size_t i = 0; i < n; ++i) index.Add(image_ids[i], words[i]);
  index.Finalize();
  std::vector<ImagePairList> per_query(n);
  ParallelFor(0, n, options.num_threads, [&](size_t i) {
    // The adaptive rule needs the query's score floor: the median score over all other images.
    const bool adaptive = options.min_score_ratio > 0;
    std::vector<RetrievalResult> results = index.QueryIndexed(image_ids[i], adaptive ? n : static_cast<size_t>(options.top_k));
    double floor_score = 0;
    if (adaptive && !results.empty()) {
      // Results are sorted best first; images sharing no word (not in results) score 0.
      const size_t median = (n - 1) / 2;
      floor_score = median < results.size() ? results[median].score : 0;
      results.resize(std::min(results.size(), static_cast<size_t>(options.top_k)));
    }
    const size_t keep = AdaptiveCut(results, floor_score, options);
    for (size_t j = 0; j < keep; ++j) per_query[i].emplace_back(image_ids[i], results[j].image_id);
  });
  ReportProgress(progress, "Query", n, n);
  ImagePairList pairs;
  for (const auto& list : per_query) pairs.insert(pairs.end(), list.begin(), list.end());
  NormalizePairs(&pairs);
  return pairs;
}

VocabTree TrainTreeOnSample(const std::vector<Descriptors>& descriptors, const AutoTreeOptions& options,
                            const ProgressCallback& progress) {
  options.Check();
  std::vector<size_t> offsets(descriptors.size() + 1, 0);
  for (size_t i = 0; i < descriptors.size(); ++i) offsets[i + 1] = offsets[i] + descriptors[i].rows();
  const size_t total = offsets.back();
  if (total == 0) throw InputError("cannot train a vocabulary tree: no descriptors");
  std::vector<size_t> chosen;
  if (total <= options.max_descriptors) {
    chosen.resize(total);
    std::iota(chosen.begin(), chosen.end(), size_t{0});
  } else {  // Floyd's sampling without replacement
    Rng rng = MakeRng(options.tree.seed, 0x5A3B1E);
    std::unordered_set<size_t> set;
    for (size_t j = total - options.max_descriptors; j < total; ++j) {
      const size_t t = std::uniform_int_distribution<size_t>(0, j)(rng);
      set.insert(set.count(t) ? j : t);
    }
    chosen.assign(set.begin(), set.end());
    std::sort(chosen.begin(), chosen.end());
  }
  FloatDescriptors sample(static_cast<Eigen::Index>(chosen.size()), 128);
  size_t image = 0;
  for (size_t s = 0; s < chosen.size(); ++s) {
    while (offsets[image + 1] <= chosen[s]) ++image;
    sample.row(static_cast<Eigen::Index>(s)) =
        descriptors[image].row(static_cast<Eigen::Index>(chosen[s] - offsets[image])).cast<float>();
  }
  VocabTreeOptions tree_options = options.tree;
  if (options.adapt_depth) tree_options.depth = AutoTreeDepth(chosen.size(), options);
  return VocabTree::Train(sample, tree_options, progress);
}

RetrievalReport SelectRetrievalPairs(const Database& database, const VocabTree* tree,
                                     const RetrievalOptions& options, const AutoTreeOptions& auto_tree,
                                     const ProgressCallback& progress) {
  options.Check();
  Timer timer;
  RetrievalReport report;
  std::vector<image_t> ids;
  std::vector<Descriptors> descriptors;
  const std::vector<ImageRecord> images = database.ReadAllImages();
  for (size_t i = 0; i < images.size(); ++i) {
    const image_t id = images[i].image_id;
    ReportProgress(progress, "Read features", i + 1, images.size());
    if (!database.ExistsDescriptors(id) || !database.ExistsKeypoints(id)) continue;
    Descriptors selected =
        SelectTopScaleFeatures(database.ReadKeypoints(id), database.ReadDescriptors(id), options.num_features);
    if (selected.rows() == 0) continue;
    ids.push_back(id);
    descriptors.push_back(std::move(selected));
  }
  report.num_images = ids.size();
  const bool need_tree = ids.size() >= 2 && (static_cast<size_t>(options.top_k) < ids.size() - 1 ||
                                             options.min_score_ratio > 0);
  std::optional<VocabTree> trained;
  if (tree == nullptr && need_tree) {
    trained = TrainTreeOnSample(descriptors, auto_tree, progress);
    tree = &*trained;
    report.trained_tree = true;
  }
  report.num_words = tree != nullptr ? tree->NumWords() : 0;
  if (tree != nullptr) {
    report.pairs = RetrievalPairs(*tree, ids, descriptors, options, progress);
  } else {
    report.pairs = ExhaustivePairs(ids);  // K >= N - 1: retrieval would return every pair
  }
  report.seconds = timer.ElapsedSeconds();
  return report;
}

}  // namespace psfm
