#include "retrieval/inverted_index.h"

#include <algorithm>
#include <cmath>

#include "core/check.h"

namespace psfm {

BowVector MakeBowVector(const std::vector<word_t>& words, const std::vector<double>& idf) {
  std::vector<word_t> sorted = words;
  std::sort(sorted.begin(), sorted.end());
  BowVector v;
  double norm = 0;
  for (size_t i = 0; i < sorted.size();) {
    size_t j = i;
    while (j < sorted.size() && sorted[j] == sorted[i]) ++j;
    PSFM_CHECK_MSG(sorted[i] < idf.size(), "word id " << sorted[i] << " outside the vocabulary");
    const double weight = static_cast<double>(j - i) * idf[sorted[i]];
    if (weight > 0) {
      v.emplace_back(sorted[i], weight);
      norm += weight;
    }
    i = j;
  }
  for (auto& entry : v) entry.second /= norm;
  return v;
}

double L1Score(const BowVector& q, const BowVector& d) {
  double score = 0;
  size_t i = 0, j = 0;
  while (i < q.size() && j < d.size()) {
    if (q[i].first < d[j].first) {
      ++i;
    } else if (d[j].first < q[i].first) {
      ++j;
    } else {
      const double a = q[i].second, b = d[j].second;
      score += std::abs(a) + std::abs(b) - std::abs(a - b);
      ++i;
      ++j;
    }
  }
  return score;
}

InvertedIndex::InvertedIndex(const VocabTree& tree, const InvertedIndexOptions& options)
    : tree_(tree), options_(options) {}

void InvertedIndex::Add(image_t image_id, std::vector<word_t> words) {
  PSFM_CHECK_MSG(!finalized_, "InvertedIndex::Add after Finalize");
  PSFM_CHECK_MSG(slot_of_.count(image_id) == 0, "image " << image_id << " indexed twice");
  for (word_t w : words) PSFM_CHECK_MSG(w < tree_.NumWords(), "word id " << w << " outside the vocabulary");
  slot_of_[image_id] = static_cast<uint32_t>(image_ids_.size());
  image_ids_.push_back(image_id);
  image_words_.push_back(std::move(words));
}

void InvertedIndex::Finalize() {
  PSFM_CHECK(!finalized_);
  idf_ = options_.idf_from_index ? InverseDocumentFrequencies(tree_.NumWords(), image_words_) : tree_.idf();
  vectors_.resize(image_ids_.size());
  postings_.assign(tree_.NumWords(), {});
  for (size_t slot = 0; slot < image_ids_.size(); ++slot) {
    vectors_[slot] = MakeBowVector(image_words_[slot], idf_);
    for (const auto& [w, weight] : vectors_[slot]) postings_[w].emplace_back(static_cast<uint32_t>(slot), weight);
  }
  image_words_.clear();
  image_words_.shrink_to_fit();
  finalized_ = true;
}

const BowVector& InvertedIndex::Vector(image_t image_id) const {
  PSFM_CHECK(finalized_);
  auto it = slot_of_.find(image_id);
  PSFM_CHECK_MSG(it != slot_of_.end(), "image " << image_id << " is not indexed");
  return vectors_[it->second];
}

std::vector<RetrievalResult> InvertedIndex::Query(const std::vector<word_t>& words, size_t k,
                                                  image_t exclude) const {
  PSFM_CHECK(finalized_);
  return QueryVector(MakeBowVector(words, idf_), k, exclude);
}

std::vector<RetrievalResult> InvertedIndex::QueryIndexed(image_t image_id, size_t k) const {
  return QueryVector(Vector(image_id), k, image_id);
}

std::vector<RetrievalResult> InvertedIndex::QueryVector(const BowVector& q, size_t k, image_t exclude) const {
  PSFM_CHECK(finalized_);
  std::vector<double> scores(image_ids_.size(), 0.0);
  std::vector<char> touched(image_ids_.size(), 0);
  for (const auto& [w, qw] : q) {
    for (const auto& [slot, dw] : postings_[w]) {
      scores[slot] += std::abs(qw) + std::abs(dw) - std::abs(qw - dw);
      touched[slot] = 1;
    }
  }
  std::vector<RetrievalResult> results;
  for (size_t slot = 0; slot < image_ids_.size(); ++slot) {
    if (touched[slot] && image_ids_[slot] != exclude) results.push_back({image_ids_[slot], scores[slot]});
  }
  auto better = [](const RetrievalResult& a, const RetrievalResult& b) {
    return a.score != b.score ? a.score > b.score : a.image_id < b.image_id;
  };
  const size_t keep = std::min(k, results.size());
  std::partial_sort(results.begin(), results.begin() + static_cast<std::ptrdiff_t>(keep), results.end(), better);
  results.resize(keep);
  return results;
}

}  // namespace psfm
