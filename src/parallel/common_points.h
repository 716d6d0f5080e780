// Common 3D points between a source (cluster) model and a reference (merged) model through the
// correspondence graph of feature matches (paper section III-C.3, Fig. 5):
//   (1) for each source 3D point P_s take its observations f = (image, keypoint);
//   (2) map each observation through the feature matches to keypoints of reference images
//       (an image registered in both models maps to itself);
//   (3) take the reference 3D point P_r observed by that keypoint;
//   (4) collect every distinct pair (P_s, P_r), counting how many matches support it.
#pragma once

#include <vector>

#include "parallel/match_source.h"
#include "scene/scene.h"

namespace psfm {

struct CommonPoint {
  point3D_t source_point3D_id = kInvalidPoint3DId;
  point3D_t reference_point3D_id = kInvalidPoint3DId;
  int num_votes = 0;  // matches (or shared keypoints) linking the two points
};

struct CommonPointsStats {
  size_t num_pairs_loaded = 0;    // image pairs whose matches were read
  size_t num_matches_loaded = 0;  // feature matches read
  size_t rows_read = 0;           // match blobs this query read from the database (cache misses)
  size_t bytes_read = 0;          // their bytes
  double time_s = 0;
};

// Pure kernel: distinct (P_s, P_r) pairs linked by `matches` (pairs between source and reference
// images, idx1 in the smaller image id) or by keypoints of images registered in both models.
// Sorted by (source id, reference id).
std::vector<CommonPoint> FindCommonPoints(const Reconstruction& source, const Reconstruction& reference,
                                          const PairMatches& matches);

// Loads the matches between the registered images of both models from `matches` (on demand for
// a DatabaseMatchSource) and runs FindCommonPoints.
std::vector<CommonPoint> FindCommonPoints(const MatchSource& matches, const Reconstruction& source,
                                          const Reconstruction& reference, CommonPointsStats* stats = nullptr);

// One reference point per source point and one source point per reference point: keeps the
// pairs with the most votes (ties: smaller ids), greedily. Input as FindCommonPoints returns it.
std::vector<CommonPoint> UniqueCommonPoints(const std::vector<CommonPoint>& common);

}  // namespace psfm
