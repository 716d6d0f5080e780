#include "scene/tracks.h"

#include <algorithm>
#include <map>
#include <numeric>
#include <string>

#include "core/check.h"

namespace psfm {
namespace {

// Union–find with path halving and union by smaller index (deterministic roots).
class DisjointSets {
 public:
  explicit DisjointSets(size_t n) : parent_(n) { std::iota(parent_.begin(), parent_.end(), size_t{0}); }
  size_t Find(size_t x) {
    while (parent_[x] != x) {
      parent_[x] = parent_[parent_[x]];
      x = parent_[x];
    }
    return x;
  }
  void Union(size_t a, size_t b) {
    a = Find(a);
    b = Find(b);
    if (a == b) return;
    if (a < b) std::swap(a, b);
    parent_[a] = b;
  }

 private:
  std::vector<size_t> parent_;
};

}  // namespace

FeatureTracks BuildTracks(const MapperInput& input) {
  // Global feature index = offset of the image + point2D index.
  std::map<image_t, size_t> offsets;
  std::vector<image_t> owner;  // image of each global feature
  size_t total = 0;
  for (const auto& [id, image] : input.images) {
    offsets[id] = total;
    total += image.keypoints.size();
    owner.insert(owner.end(), image.keypoints.size(), id);
  }
  DisjointSets sets(total);
  std::vector<char> matched(total, 0);
  for (const MapperPair& pair : input.pairs) {
    auto it1 = offsets.find(pair.image_id1);
    auto it2 = offsets.find(pair.image_id2);
    if (it1 == offsets.end() || it2 == offsets.end())
      throw InputError("mapper input: pair (" + std::to_string(pair.image_id1) + ", " +
                       std::to_string(pair.image_id2) + ") refers to an unknown image");
    const size_t n1 = input.images.at(pair.image_id1).keypoints.size();
    const size_t n2 = input.images.at(pair.image_id2).keypoints.size();
    for (const FeatureMatch& m : pair.matches) {
      if (m.idx1 >= n1 || m.idx2 >= n2)
        throw InputError("mapper input: pair (" + std::to_string(pair.image_id1) + ", " +
                         std::to_string(pair.image_id2) + ") has a keypoint index out of range");
      const size_t a = it1->second + m.idx1, b = it2->second + m.idx2;
      matched[a] = matched[b] = 1;
      sets.Union(a, b);
    }
  }
  // Group features by root; roots are the smallest index of the component, so iterating
  // features in order visits components in order of their first element.
  std::vector<size_t> track_of_root(total, SIZE_MAX);
  std::vector<std::vector<TrackElement>> components;
  for (size_t f = 0; f < total; ++f) {
    if (!matched[f]) continue;
    const size_t root = sets.Find(f);
    if (track_of_root[root] == SIZE_MAX) {
      track_of_root[root] = components.size();
      components.emplace_back();
    }
    components[track_of_root[root]].push_back(
        TrackElement{owner[f], static_cast<point2D_t>(f - offsets[owner[f]])});
  }
  FeatureTracks result;
  for (auto& comp : components) {
    // Elements are already sorted by (image, index) because features are visited in order.
    std::vector<TrackElement> clean;
    bool conflict = false;
    for (size_t i = 0; i < comp.size();) {
      size_t j = i + 1;
      while (j < comp.size() && comp[j].image_id == comp[i].image_id) ++j;
      if (j - i == 1) {
        clean.push_back(comp[i]);
      } else {
        conflict = true;
        result.num_dropped_elements += j - i;
      }
      i = j;
    }
    result.num_conflicting_components += conflict;
    if (clean.size() >= 2) {
      result.tracks.push_back(std::move(clean));
    } else {
      result.num_dropped_elements += clean.size();
    }
  }
  return result;
}

}  // namespace psfm
