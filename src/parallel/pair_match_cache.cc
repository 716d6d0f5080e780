#include "parallel/pair_match_cache.h"

#include <algorithm>

namespace psfm {

const std::vector<FeatureMatch>* PairMatchCache::Find(image_pair_t pair_id) {
  auto it = index_.find(pair_id);
  if (it == index_.end()) return nullptr;
  order_.splice(order_.begin(), order_, it->second);
  return &it->second->second;
}

void PairMatchCache::Insert(image_pair_t pair_id, std::vector<FeatureMatch> matches) {
  const size_t bytes = BytesOf(matches);
  if (bytes > max_bytes_ || index_.count(pair_id)) return;
  while (bytes_ + bytes > max_bytes_ && !order_.empty()) {
    bytes_ -= BytesOf(order_.back().second);
    index_.erase(order_.back().first);
    order_.pop_back();
  }
  order_.emplace_front(pair_id, std::move(matches));
  index_[pair_id] = order_.begin();
  bytes_ += bytes;
  peak_bytes_ = std::max(peak_bytes_, bytes_);
}

}  // namespace psfm
