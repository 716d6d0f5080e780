// Where merging gets feature matches and keypoints from. Two implementations, the two
// correspondence-graph strategies of the paper (section IV-C, Fig. 10):
//   DatabaseMatchSource   on demand: every query reads only the matches between the two image
//                         sets it is asked about: the pairs come from an image -> neighbours
//                         index of pair ids (read once, no blobs), the blobs by key
//                         (Database::ReadInlierMatches), through a bounded LRU cache;
//   InMemoryMatchSource   all at once: every verified match of the block is held in memory and
//                         queries are answered from an image -> pairs index.
// Both answer the same queries with the same matches, so merging results do not depend on the
// choice; only memory and time do.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "features/database.h"
#include "parallel/pair_match_cache.h"
#include "scene/mapper_input.h"

namespace psfm {

// Verified matches per pair, as Database returns them: idx1 is in the smaller image id.
using PairMatches = std::vector<std::pair<image_pair_t, std::vector<FeatureMatch>>>;
// Which pairs (image_id1 < image_id2) a query keeps; decided before any match is read.
using PairFilter = std::function<bool(image_t, image_t)>;

// Database reads of a match source, cumulative since its construction (all zero in memory).
struct MatchIoStats {
  size_t index_rows = 0;      // two_view_geometries rows read to build the pair index (once)
  size_t index_bytes = 0;     // bytes of those rows' columns read (pair_id, rows: 12 per row)
  size_t rows_read = 0;       // match blobs read by key
  size_t bytes_read = 0;      // bytes of those blobs
  size_t cache_hits = 0;      // pairs answered from the cache
  size_t num_queries = 0;     // MatchesBetween calls
  size_t max_rows_per_query = 0;
  size_t peak_cache_bytes = 0;
};

class MatchSource {
 public:
  virtual ~MatchSource() = default;
  // Matches of every pair with one image in `a` and the other in `b` (an image in both sets
  // pairs with images of either), sorted by pair id; with `keep`, only the pairs it accepts.
  virtual PairMatches MatchesBetween(const std::vector<image_t>& a, const std::vector<image_t>& b,
                                     const PairFilter& keep) const = 0;
  PairMatches MatchesBetween(const std::vector<image_t>& a, const std::vector<image_t>& b) const {
    return MatchesBetween(a, b, PairFilter());
  }
  // Camera, name and keypoints of one image; nullopt if the image is unknown.
  virtual std::optional<MapperImage> ReadImage(image_t image_id) const = 0;
  virtual std::optional<Camera> ReadCamera(camera_t camera_id) const = 0;
  // Number of matches held in memory by the source itself (on demand: none but the cache).
  virtual size_t NumResidentMatches() const = 0;
  virtual MatchIoStats IoStats() const { return {}; }
};

// On-demand strategy over a workspace database (the paper's choice). Not thread-safe.
class DatabaseMatchSource : public MatchSource {
 public:
  static constexpr size_t kDefaultCacheBytes = size_t{256} << 20;
  // database must outlive the source. Reads the pair ids and inlier counts of every verified
  // pair once (no blobs). cache_max_bytes bounds the match cache (0: no cache).
  explicit DatabaseMatchSource(const Database* database, int min_num_inliers = 15,
                               size_t cache_max_bytes = kDefaultCacheBytes);
  using MatchSource::MatchesBetween;
  // Reads only the blobs of the pairs between a and b (rows read = pairs not in the cache).
  PairMatches MatchesBetween(const std::vector<image_t>& a, const std::vector<image_t>& b,
                             const PairFilter& keep) const override;
  std::optional<MapperImage> ReadImage(image_t image_id) const override;
  std::optional<Camera> ReadCamera(camera_t camera_id) const override;
  size_t NumResidentMatches() const override { return cache_.bytes() / sizeof(FeatureMatch); }
  MatchIoStats IoStats() const override;

 private:
  std::vector<image_pair_t> PairIdsBetween(const std::vector<image_t>& a, const std::vector<image_t>& b,
                                           const PairFilter& keep) const;

  const Database* database_;
  int min_num_inliers_;
  std::map<image_t, ImageRecord> records_;
  // Verified pairs with >= min_num_inliers matches: image -> other images, increasing.
  std::unordered_map<image_t, std::vector<image_t>> neighbors_;
  mutable PairMatchCache cache_;
  mutable MatchIoStats io_;
};

// All-at-once strategy: holds the complete correspondence data (e.g. a MapperInput of all
// images, or LoadMapperInput(database) of all images).
class InMemoryMatchSource : public MatchSource {
 public:
  explicit InMemoryMatchSource(MapperInput input);
  using MatchSource::MatchesBetween;
  PairMatches MatchesBetween(const std::vector<image_t>& a, const std::vector<image_t>& b,
                             const PairFilter& keep) const override;
  std::optional<MapperImage> ReadImage(image_t image_id) const override;
  std::optional<Camera> ReadCamera(camera_t camera_id) const override;
  size_t NumResidentMatches() const override { return num_matches_; }

 private:
  MapperInput input_;
  std::unordered_map<image_t, std::vector<size_t>> pairs_of_image_;  // indices into input_.pairs
  size_t num_matches_ = 0;
};

}  // namespace psfm
