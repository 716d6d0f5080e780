// Correspondence graph of a MapperInput: for a feature f of image i, the features of other
// images matched to it (CSR arrays, O(1) lookup), and the number of matches per image pair.
// Built from whatever subset of images the caller loaded (a cluster, the WCDS set, all).
#pragma once

#include <cstddef>
#include <unordered_map>
#include <utility>
#include <vector>

#include "core/types.h"
#include "scene/mapper_input.h"
#include "scene/scene.h"

namespace psfm {

class CorrespondenceGraph {
 public:
  // A contiguous range of correspondences (image_id, point2D_idx), ordered by image id.
  struct Range {
    const TrackElement* first = nullptr;
    const TrackElement* last = nullptr;
    const TrackElement* begin() const { return first; }
    const TrackElement* end() const { return last; }
    size_t size() const { return static_cast<size_t>(last - first); }
    bool empty() const { return first == last; }
  };

  // Throws InputError (naming the pair) when a match refers to an unknown image or keypoint.
  // Duplicate matches of a pair are kept once; pairs with fewer than min_num_matches matches
  // are ignored.
  explicit CorrespondenceGraph(const MapperInput& input, int min_num_matches = 0);

  const std::vector<image_t>& ImageIds() const { return image_ids_; }  // increasing
  bool HasImage(image_t image_id) const { return index_.count(image_id) > 0; }
  size_t NumPoints2D(image_t image_id) const;
  // Features of the image with at least one correspondence.
  size_t NumObservations(image_t image_id) const;
  Range FindCorrespondences(image_t image_id, point2D_t point2D_idx) const;
  size_t NumCorrespondences(image_t image_id, point2D_t point2D_idx) const {
    return FindCorrespondences(image_id, point2D_idx).size();
  }
  // Number of (kept) matches between two images, 0 if none.
  int NumCorrespondencesBetween(image_t a, image_t b) const;
  // (other image, number of matches), ordered by other image id.
  const std::vector<std::pair<image_t, int>>& Neighbors(image_t image_id) const;
  // Matches between a and b as (idx in a, idx in b), ordered by the index in a.
  std::vector<FeatureMatch> FindMatchesBetween(image_t a, image_t b) const;

  // Dense index of an image (position in ImageIds()) and global index of a feature; useful
  // for per-feature arrays kept by the mapper.
  size_t ImageIndex(image_t image_id) const;
  size_t FeatureIndex(image_t image_id, point2D_t point2D_idx) const {
    return feature_offset_[ImageIndex(image_id)] + point2D_idx;
  }
  size_t NumFeatures() const { return feature_offset_.back(); }

 private:
  std::vector<image_t> image_ids_;
  std::unordered_map<image_t, size_t> index_;
  std::vector<size_t> feature_offset_;   // per image, + sentinel
  std::vector<size_t> corr_offset_;      // per global feature, + sentinel
  std::vector<TrackElement> corrs_;
  std::vector<size_t> num_observations_;
  std::vector<std::vector<std::pair<image_t, int>>> neighbors_;
};

}  // namespace psfm
