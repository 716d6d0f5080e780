// A byte-bounded least-recently-used cache of verified matches per image pair, for the on-demand
// match source of merging (match_source.h): merge rounds re-query the same cluster against a
// growing merged model, so most pairs of a query were read by an earlier one.
#pragma once

#include <cstddef>
#include <list>
#include <unordered_map>
#include <utility>
#include <vector>

#include "features/database.h"

namespace psfm {

class PairMatchCache {
 public:
  // max_bytes: bound on the matches held (8 bytes per match); 0 disables the cache.
  explicit PairMatchCache(size_t max_bytes) : max_bytes_(max_bytes) {}
  // The cached matches of the pair (marked most recently used), or nullptr.
  const std::vector<FeatureMatch>* Find(image_pair_t pair_id);
  // Stores the matches, evicting least recently used pairs beyond the bound (a pair larger
  // than the bound is not stored).
  void Insert(image_pair_t pair_id, std::vector<FeatureMatch> matches);
  size_t bytes() const { return bytes_; }
  size_t peak_bytes() const { return peak_bytes_; }
  static size_t BytesOf(const std::vector<FeatureMatch>& m) { return m.size() * sizeof(FeatureMatch); }

 private:
  using Entry = std::pair<image_pair_t, std::vector<FeatureMatch>>;
  size_t max_bytes_;
  size_t bytes_ = 0;
  size_t peak_bytes_ = 0;
  std::list<Entry> order_;  // most recently used first
  std::unordered_map<image_pair_t, std::list<Entry>::iterator> index_;
};

}  // namespace psfm
