// Where merging gets feature matches and keypoints from. Two implementations, the two
// correspondence-graph strategies of the paper (section IV-C, Fig. 10):
//   DatabaseMatchSource   on demand: every query reads only the matches between the two image
//                         sets it is asked about (Database::ReadInlierMatchesBetween);
//   InMemoryMatchSource   all at once: every verified match of the block is held in memory and
//                         queries are answered from an image -> pairs index.
// Both answer the same queries with the same matches, so merging results do not depend on the
// choice; only memory and time do.
#pragma once

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "features/database.h"
#include "scene/mapper_input.h"

namespace psfm {

// Verified matches per pair, as Database returns them: idx1 is in the smaller image id.
using PairMatches = std::vector<std::pair<image_pair_t, std::vector<FeatureMatch>>>;

class MatchSource {
 public:
  virtual ~MatchSource() = default;
  // Matches of every pair with one image in `a` and the other in `b` (an image in both sets
  // pairs with images of either), sorted by pair id.
  virtual PairMatches MatchesBetween(const std::vector<image_t>& a, const std::vector<image_t>& b) const = 0;
  // Camera, name and keypoints of one image; nullopt if the image is unknown.
  virtual std::optional<MapperImage> ReadImage(image_t image_id) const = 0;
  virtual std::optional<Camera> ReadCamera(camera_t camera_id) const = 0;
  // Number of matches currently held in memory by the source itself (0 for on-demand).
  virtual size_t NumResidentMatches() const = 0;
};

// On-demand strategy over a workspace database (the paper's choice). Not thread-safe.
class DatabaseMatchSource : public MatchSource {
 public:
  // database must outlive the source.
  explicit DatabaseMatchSource(const Database* database, int min_num_inliers = 15);
  PairMatches MatchesBetween(const std::vector<image_t>& a, const std::vector<image_t>& b) const override;
  std::optional<MapperImage> ReadImage(image_t image_id) const override;
  std::optional<Camera> ReadCamera(camera_t camera_id) const override;
  size_t NumResidentMatches() const override { return 0; }

 private:
  const Database* database_;
  int min_num_inliers_;
  std::map<image_t, ImageRecord> records_;
};

// All-at-once strategy: holds the complete correspondence data (e.g. a MapperInput of all
// images, or LoadMapperInput(database) of all images).
class InMemoryMatchSource : public MatchSource {
 public:
  explicit InMemoryMatchSource(MapperInput input);
  PairMatches MatchesBetween(const std::vector<image_t>& a, const std::vector<image_t>& b) const override;
  std::optional<MapperImage> ReadImage(image_t image_id) const override;
  std::optional<Camera> ReadCamera(camera_t camera_id) const override;
  size_t NumResidentMatches() const override { return num_matches_; }

 private:
  MapperInput input_;
  std::unordered_map<image_t, std::vector<size_t>> pairs_of_image_;  // indices into input_.pairs
  size_t num_matches_ = 0;
};

}  // namespace psfm
