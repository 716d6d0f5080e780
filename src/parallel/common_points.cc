#include "parallel/common_points.h"

#include <algorithm>
#include <map>
#include <utility>

#include "core/timer.h"

namespace psfm {
namespace {

// The 3D point observed by (image, keypoint) in a model, or kInvalidPoint3DId.
point3D_t ObservedPoint(const Reconstruction& rec, image_t image_id, point2D_t idx) {
  auto it = rec.images.find(image_id);
  if (it == rec.images.end() || !it->second.registered) return kInvalidPoint3DId;
  const auto& points2D = it->second.points2D;
  if (idx >= points2D.size()) return kInvalidPoint3DId;
  return points2D[idx].point3D_id;
}

using VoteMap = std::map<std::pair<point3D_t, point3D_t>, int>;

void Vote(point3D_t s, point3D_t r, VoteMap* votes) {
  if (s != kInvalidPoint3DId && r != kInvalidPoint3DId) ++(*votes)[{s, r}];
}

}  // namespace

std::vector<CommonPoint> FindCommonPoints(const Reconstruction& source, const Reconstruction& reference,
                                          const PairMatches& matches) {
  VoteMap votes;
  // Images registered in both models: the same keypoint is the same observation.
  for (const auto& [image_id, image] : source.images) {
    if (!image.registered) continue;
    for (point2D_t idx = 0; idx < image.points2D.size(); ++idx) {
      if (!image.points2D[idx].HasPoint3D()) continue;
      Vote(image.points2D[idx].point3D_id, ObservedPoint(reference, image_id, idx), &votes);
    }
  }
  for (const auto& [pair_id, pair_matches] : matches) {
    const auto [id1, id2] = PairIdToImages(pair_id);
    for (const FeatureMatch& m : pair_matches) {
      Vote(ObservedPoint(source, id1, m.idx1), ObservedPoint(reference, id2, m.idx2), &votes);
      Vote(ObservedPoint(source, id2, m.idx2), ObservedPoint(reference, id1, m.idx1), &votes);
    }
  }
  std::vector<CommonPoint> out;
  out.reserve(votes.size());
  for (const auto& [key, n] : votes) out.push_back({key.first, key.second, n});
  return out;
}

std::vector<CommonPoint> FindCommonPoints(const MatchSource& source_of_matches, const Reconstruction& source,
                                          const Reconstruction& reference, CommonPointsStats* stats) {
  Timer timer;
  const PairMatches matches =
      source_of_matches.MatchesBetween(RegisteredImageIds(source), RegisteredImageIds(reference));
  std::vector<CommonPoint> common = FindCommonPoints(source, reference, matches);
  if (stats != nullptr) {
    stats->num_pairs_loaded = matches.size();
    stats->num_matches_loaded = 0;
    for (const auto& pm : matches) stats->num_matches_loaded += pm.second.size();
    stats->time_s = timer.ElapsedSeconds();
  }
  return common;
}

std::vector<CommonPoint> UniqueCommonPoints(const std::vector<CommonPoint>& common) {
  std::vector<CommonPoint> order = common;
  std::stable_sort(order.begin(), order.end(),
                   [](const CommonPoint& a, const CommonPoint& b) { return a.num_votes > b.num_votes; });
  std::map<point3D_t, bool> used_source, used_reference;
  std::vector<CommonPoint> out;
  for (const CommonPoint& c : order) {
    if (used_source.count(c.source_point3D_id) || used_reference.count(c.reference_point3D_id)) continue;
    used_source[c.source_point3D_id] = true;
    used_reference[c.reference_point3D_id] = true;
    out.push_back(c);
  }
  std::sort(out.begin(), out.end(), [](const CommonPoint& a, const CommonPoint& b) {
    return std::make_pair(a.source_point3D_id, a.reference_point3D_id) <
           std::make_pair(b.source_point3D_id, b.reference_point3D_id);
  });
  return out;
}

}  // namespace psfm
