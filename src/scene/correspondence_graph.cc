#include "scene/correspondence_graph.h"

#include <algorithm>
#include <string>

#include "core/check.h"

namespace psfm {
namespace {

std::string PairName(const MapperPair& pair) {
  return "(" + std::to_string(pair.image_id1) + ", " + std::to_string(pair.image_id2) + ")";
}

}  // namespace

CorrespondenceGraph::CorrespondenceGraph(const MapperInput& input, int min_num_matches) {
  feature_offset_.push_back(0);
  for (const auto& [id, image] : input.images) {
    index_[id] = image_ids_.size();
    image_ids_.push_back(id);
    feature_offset_.push_back(feature_offset_.back() + image.keypoints.size());
  }
  const size_t num_features = feature_offset_.back();
  neighbors_.resize(image_ids_.size());

  // Validate, deduplicate and count per feature (pass 1), then fill the CSR arrays (pass 2).
  std::vector<std::vector<FeatureMatch>> pair_matches(input.pairs.size());
  std::vector<size_t> counts(num_features + 1, 0);
  for (size_t p = 0; p < input.pairs.size(); ++p) {
    const MapperPair& pair = input.pairs[p];
    if (pair.image_id1 == pair.image_id2) throw InputError("mapper input: pair " + PairName(pair) + " is a self-match");
    if (!HasImage(pair.image_id1) || !HasImage(pair.image_id2))
      throw InputError("mapper input: pair " + PairName(pair) + " refers to an unknown image");
    const size_t n1 = NumPoints2D(pair.image_id1), n2 = NumPoints2D(pair.image_id2);
    std::vector<FeatureMatch> matches = pair.matches;
    for (const FeatureMatch& m : matches)
      if (m.idx1 >= n1 || m.idx2 >= n2)
        throw InputError("mapper input: pair " + PairName(pair) + " has a keypoint index out of range");
    std::sort(matches.begin(), matches.end(), [](const FeatureMatch& a, const FeatureMatch& b) {
      return a.idx1 != b.idx1 ? a.idx1 < b.idx1 : a.idx2 < b.idx2;
    });
    matches.erase(std::unique(matches.begin(), matches.end()), matches.end());
    if (static_cast<int>(matches.size()) < std::max(1, min_num_matches)) continue;
    for (const FeatureMatch& m : matches) {
      ++counts[FeatureIndex(pair.image_id1, m.idx1)];
      ++counts[FeatureIndex(pair.image_id2, m.idx2)];
    }
    const int n = static_cast<int>(matches.size());
    neighbors_[ImageIndex(pair.image_id1)].emplace_back(pair.image_id2, n);
    neighbors_[ImageIndex(pair.image_id2)].emplace_back(pair.image_id1, n);
    pair_matches[p] = std::move(matches);
  }
  corr_offset_.assign(num_features + 1, 0);
  for (size_t f = 0; f < num_features; ++f) corr_offset_[f + 1] = corr_offset_[f] + counts[f];
  corrs_.resize(corr_offset_.back());
  std::vector<size_t> fill(corr_offset_.begin(), corr_offset_.end() - 1);
  for (size_t p = 0; p < input.pairs.size(); ++p) {
    const MapperPair& pair = input.pairs[p];
    for (const FeatureMatch& m : pair_matches[p]) {
      corrs_[fill[FeatureIndex(pair.image_id1, m.idx1)]++] = TrackElement{pair.image_id2, m.idx2};
      corrs_[fill[FeatureIndex(pair.image_id2, m.idx2)]++] = TrackElement{pair.image_id1, m.idx1};
    }
  }
  // Order each feature's correspondences by (image, index) so that iteration is canonical.
  num_observations_.assign(image_ids_.size(), 0);
  for (size_t i = 0; i < image_ids_.size(); ++i) {
    for (size_t f = feature_offset_[i]; f < feature_offset_[i + 1]; ++f) {
      std::sort(corrs_.begin() + corr_offset_[f], corrs_.begin() + corr_offset_[f + 1],
                [](const TrackElement& a, const TrackElement& b) {
                  return a.image_id != b.image_id ? a.image_id < b.image_id : a.point2D_idx < b.point2D_idx;
                });
      num_observations_[i] += corr_offset_[f + 1] > corr_offset_[f];
    }
    std::sort(neighbors_[i].begin(), neighbors_[i].end());
    // Pairs listed twice (a and b swapped) are merged into one neighbour entry.
    auto& nb = neighbors_[i];
    size_t out = 0;
    for (size_t k = 0; k < nb.size(); ++k) {
      if (out > 0 && nb[out - 1].first == nb[k].first) {
        nb[out - 1].second += nb[k].second;
      } else {
        nb[out++] = nb[k];
      }
    }
    nb.resize(out);
  }
}

size_t CorrespondenceGraph::ImageIndex(image_t image_id) const {
  auto it = index_.find(image_id);
  PSFM_CHECK_MSG(it != index_.end(), "image " << image_id << " not in the correspondence graph");
  return it->second;
}

size_t CorrespondenceGraph::NumPoints2D(image_t image_id) const {
  const size_t i = ImageIndex(image_id);
  return feature_offset_[i + 1] - feature_offset_[i];
}

size_t CorrespondenceGraph::NumObservations(image_t image_id) const {
  return num_observations_[ImageIndex(image_id)];
}

CorrespondenceGraph::Range CorrespondenceGraph::FindCorrespondences(image_t image_id, point2D_t point2D_idx) const {
  const size_t i = ImageIndex(image_id);
  PSFM_CHECK(point2D_idx < feature_offset_[i + 1] - feature_offset_[i]);
  const size_t f = feature_offset_[i] + point2D_idx;
  return Range{corrs_.data() + corr_offset_[f], corrs_.data() + corr_offset_[f + 1]};
}

int CorrespondenceGraph::NumCorrespondencesBetween(image_t a, image_t b) const {
  const auto& nb = neighbors_[ImageIndex(a)];
  auto it = std::lower_bound(nb.begin(), nb.end(), std::make_pair(b, 0));
  return (it != nb.end() && it->first == b) ? it->second : 0;
}

const std::vector<std::pair<image_t, int>>& CorrespondenceGraph::Neighbors(image_t image_id) const {
  return neighbors_[ImageIndex(image_id)];
}

std::vector<FeatureMatch> CorrespondenceGraph::FindMatchesBetween(image_t a, image_t b) const {
  std::vector<FeatureMatch> matches;
  const size_t n = NumPoints2D(a);
  for (point2D_t f = 0; f < n; ++f)
    for (const TrackElement& c : FindCorrespondences(a, f))
      if (c.image_id == b) matches.push_back(FeatureMatch{f, c.point2D_idx});
  return matches;
}

}  // namespace psfm
