#include "parallel/common_points.h"

#include <algorithm>
#include <map>
#include <vector>
#include <utility>

#include "core/timer.h"

namespace psfm {
namespace {

// The keypoint -> 3D point table of an image registered in `rec`, or nullptr.
const std::vector<Point2D>* RegisteredPoints(const Reconstruction& rec, image_t image_id) {
  auto it = rec.images.find(image_id);
  return it == rec.images.end() || !it->second.registered ? nullptr : &it->second.points2D;
}

point3D_t PointAt(const std::vector<Point2D>* points2D, point2D_t idx) {
  if (points2D == nullptr || idx >= points2D->size()) return kInvalidPoint3DId;
  return (*points2D)[idx].point3D_id;
}

// Collects (source point, reference point) links; Count() turns them into votes.
class Votes {
 public:
  void Add(point3D_t s, point3D_t r) {
    if (s != kInvalidPoint3DId && r != kInvalidPoint3DId) links_.emplace_back(s, r);
  }
  // Distinct pairs sorted by (source id, reference id), each with its number of links.
  std::vector<CommonPoint> Count() {
    std::sort(links_.begin(), links_.end());
    std::vector<CommonPoint> out;
    for (size_t i = 0; i < links_.size();) {
      size_t j = i;
      while (j < links_.size() && links_[j] == links_[i]) ++j;
      out.push_back({links_[i].first, links_[i].second, static_cast<int>(j - i)});
      i = j;
    }
    return out;
  }

 private:
  std::vector<std::pair<point3D_t, point3D_t>> links_;
};

}  // namespace

std::vector<CommonPoint> FindCommonPoints(const Reconstruction& source, const Reconstruction& reference,
                                          const PairMatches& matches) {
  Votes votes;
  // Images registered in both models: the same keypoint is the same observation.
  for (const auto& [image_id, image] : source.images) {
    if (!image.registered) continue;
    const std::vector<Point2D>* in_reference = RegisteredPoints(reference, image_id);
    if (in_reference == nullptr) continue;
    for (point2D_t idx = 0; idx < image.points2D.size(); ++idx)
      votes.Add(image.points2D[idx].point3D_id, PointAt(in_reference, idx));
  }
  for (const auto& [pair_id, pair_matches] : matches) {
    const auto [id1, id2] = PairIdToImages(pair_id);
    const std::vector<Point2D>* source1 = RegisteredPoints(source, id1);
    const std::vector<Point2D>* source2 = RegisteredPoints(source, id2);
    const std::vector<Point2D>* reference1 = RegisteredPoints(reference, id1);
    const std::vector<Point2D>* reference2 = RegisteredPoints(reference, id2);
    const bool forward = source1 != nullptr && reference2 != nullptr;
    const bool backward = source2 != nullptr && reference1 != nullptr;
    if (!forward && !backward) continue;
    for (const FeatureMatch& m : pair_matches) {
      if (forward) votes.Add(PointAt(source1, m.idx1), PointAt(reference2, m.idx2));
      if (backward) votes.Add(PointAt(source2, m.idx2), PointAt(reference1, m.idx1));
    }
  }
  return votes.Count();
}

std::vector<CommonPoint> FindCommonPoints(const MatchSource& source_of_matches, const Reconstruction& source,
                                          const Reconstruction& reference, CommonPointsStats* stats) {
  Timer timer;
  const MatchIoStats before = source_of_matches.IoStats();
  const PairMatches matches =
      source_of_matches.MatchesBetween(RegisteredImageIds(source), RegisteredImageIds(reference));
  std::vector<CommonPoint> common = FindCommonPoints(source, reference, matches);
  if (stats != nullptr) {
    stats->num_pairs_loaded = matches.size();
    stats->num_matches_loaded = 0;
    for (const auto& pm : matches) stats->num_matches_loaded += pm.second.size();
    const MatchIoStats after = source_of_matches.IoStats();
    stats->rows_read = after.rows_read - before.rows_read;
    stats->bytes_read = after.bytes_read - before.bytes_read;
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
