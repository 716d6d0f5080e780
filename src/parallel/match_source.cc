#include "parallel/match_source.h"

#include <algorithm>
#include <cstdint>
#include <set>

namespace psfm {
namespace {

bool Contains(const std::vector<image_t>& sorted, image_t id) {
  return std::binary_search(sorted.begin(), sorted.end(), id);
}

std::vector<image_t> Sorted(std::vector<image_t> ids) {
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  return ids;
}

// The pair belongs to the query when one image is in a and the other in b.
bool PairBetween(const std::vector<image_t>& a, const std::vector<image_t>& b, image_pair_t pair_id) {
  const auto [i1, i2] = PairIdToImages(pair_id);
  return (Contains(a, i1) && Contains(b, i2)) || (Contains(a, i2) && Contains(b, i1));
}

bool Keeps(const PairFilter& keep, image_pair_t pair_id) {
  if (!keep) return true;
  const auto [i1, i2] = PairIdToImages(pair_id);
  return keep(i1, i2);
}

}  // namespace

DatabaseMatchSource::DatabaseMatchSource(const Database* database, int min_num_inliers, size_t cache_max_bytes)
    : database_(database), min_num_inliers_(min_num_inliers), cache_(cache_max_bytes) {
  for (auto& record : database_->ReadAllImages()) records_[record.image_id] = record;
  const std::vector<std::pair<image_pair_t, int>> pairs = database_->ReadTwoViewGeometryNumInliers();
  io_.index_rows = pairs.size();
  io_.index_bytes = pairs.size() * (sizeof(int64_t) + sizeof(int));
  for (const auto& [pair_id, num_inliers] : pairs) {  // in pair-id order: neighbour lists sorted
    if (num_inliers < min_num_inliers_) continue;
    const auto [id1, id2] = PairIdToImages(pair_id);
    neighbors_[id1].push_back(id2);
    neighbors_[id2].push_back(id1);
  }
  for (auto& [id, others] : neighbors_) std::sort(others.begin(), others.end());
}

// Pair ids with one image in a and the other in b (sorted sets), increasing: the neighbours of
// the smaller set's images filtered by membership, O(sum of their degrees), no database access.
std::vector<image_pair_t> DatabaseMatchSource::PairIdsBetween(const std::vector<image_t>& a,
                                                              const std::vector<image_t>& b,
                                                              const PairFilter& keep) const {
  const std::vector<image_t>& small = a.size() <= b.size() ? a : b;
  std::vector<image_pair_t> ids;
  for (image_t id : small) {
    auto it = neighbors_.find(id);
    if (it == neighbors_.end()) continue;
    for (image_t other : it->second)
      if (PairBetween(a, b, PairId(id, other)) && Keeps(keep, PairId(id, other))) ids.push_back(PairId(id, other));
  }
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  return ids;
}

PairMatches DatabaseMatchSource::MatchesBetween(const std::vector<image_t>& a_in, const std::vector<image_t>& b_in,
                                                const PairFilter& keep) const {
  const std::vector<image_t> a = Sorted(a_in), b = Sorted(b_in);
  PairMatches out;
  size_t rows = 0;
  for (image_pair_t pair_id : PairIdsBetween(a, b, keep)) {
    if (const std::vector<FeatureMatch>* cached = cache_.Find(pair_id)) {
      ++io_.cache_hits;
      out.emplace_back(pair_id, *cached);
      continue;
    }
    std::vector<FeatureMatch> matches = database_->ReadInlierMatches(pair_id);
    ++rows;
    io_.bytes_read += PairMatchCache::BytesOf(matches);
    cache_.Insert(pair_id, matches);
    out.emplace_back(pair_id, std::move(matches));
  }
  io_.rows_read += rows;
  io_.max_rows_per_query = std::max(io_.max_rows_per_query, rows);
  ++io_.num_queries;
  return out;
}

MatchIoStats DatabaseMatchSource::IoStats() const {
  MatchIoStats stats = io_;
  stats.peak_cache_bytes = cache_.peak_bytes();
  return stats;
}

std::optional<MapperImage> DatabaseMatchSource::ReadImage(image_t image_id) const {
  auto it = records_.find(image_id);
  if (it == records_.end()) return std::nullopt;
  MapperImage image;
  image.image_id = image_id;
  image.camera_id = it->second.camera_id;
  image.name = it->second.name;
  for (const Keypoint& kp : database_->ReadKeypoints(image_id)) image.keypoints.emplace_back(kp.x, kp.y);
  return image;
}

std::optional<Camera> DatabaseMatchSource::ReadCamera(camera_t camera_id) const {
  return database_->ReadCamera(camera_id);
}

InMemoryMatchSource::InMemoryMatchSource(MapperInput input) : input_(std::move(input)) {
  for (size_t k = 0; k < input_.pairs.size(); ++k) {
    const MapperPair& pair = input_.pairs[k];
    pairs_of_image_[pair.image_id1].push_back(k);
    pairs_of_image_[pair.image_id2].push_back(k);
    num_matches_ += pair.matches.size();
  }
}

PairMatches InMemoryMatchSource::MatchesBetween(const std::vector<image_t>& a_in, const std::vector<image_t>& b_in,
                                                const PairFilter& keep) const {
  const std::vector<image_t> a = Sorted(a_in), b = Sorted(b_in);
  std::set<size_t> selected;
  for (image_t id : a) {
    auto it = pairs_of_image_.find(id);
    if (it == pairs_of_image_.end()) continue;
    for (size_t k : it->second) {
      const MapperPair& pair = input_.pairs[k];
      const image_pair_t pair_id = PairId(pair.image_id1, pair.image_id2);
      if (PairBetween(a, b, pair_id) && Keeps(keep, pair_id)) selected.insert(k);
    }
  }
  std::map<image_pair_t, size_t> by_pair;
  for (size_t k : selected) by_pair[PairId(input_.pairs[k].image_id1, input_.pairs[k].image_id2)] = k;
  PairMatches out;
  out.reserve(by_pair.size());
  for (const auto& [pair_id, k] : by_pair) out.emplace_back(pair_id, input_.pairs[k].matches);
  return out;
}

std::optional<MapperImage> InMemoryMatchSource::ReadImage(image_t image_id) const {
  auto it = input_.images.find(image_id);
  if (it == input_.images.end()) return std::nullopt;
  return it->second;
}

std::optional<Camera> InMemoryMatchSource::ReadCamera(camera_t camera_id) const {
  auto it = input_.cameras.find(camera_id);
  if (it == input_.cameras.end()) return std::nullopt;
  return it->second;
}

}  // namespace psfm
