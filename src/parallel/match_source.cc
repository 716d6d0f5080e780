#include "parallel/match_source.h"

#include <algorithm>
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

}  // namespace

DatabaseMatchSource::DatabaseMatchSource(const Database* database, int min_num_inliers)
    : database_(database), min_num_inliers_(min_num_inliers) {
  for (auto& record : database_->ReadAllImages()) records_[record.image_id] = record;
}

PairMatches DatabaseMatchSource::MatchesBetween(const std::vector<image_t>& a_in,
                                                const std::vector<image_t>& b_in) const {
  const std::vector<image_t> a = Sorted(a_in), b = Sorted(b_in);
  // One scan, in pair-id order; pairs with both images shared by a and b are included.
  PairMatches out;
  for (auto& [pair_id, matches] : database_->ReadInlierMatchesBetween(a, b))
    if (static_cast<int>(matches.size()) >= min_num_inliers_) out.emplace_back(pair_id, std::move(matches));
  return out;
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

PairMatches InMemoryMatchSource::MatchesBetween(const std::vector<image_t>& a_in,
                                                const std::vector<image_t>& b_in) const {
  const std::vector<image_t> a = Sorted(a_in), b = Sorted(b_in);
  std::set<size_t> selected;
  for (image_t id : a) {
    auto it = pairs_of_image_.find(id);
    if (it == pairs_of_image_.end()) continue;
    for (size_t k : it->second) {
      const MapperPair& pair = input_.pairs[k];
      if (PairBetween(a, b, PairId(pair.image_id1, pair.image_id2))) selected.insert(k);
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
