#include "mapper/point_filter.h"

#include <vector>

namespace psfm {

size_t FilterPoints(const std::set<point3D_t>& point_ids, const IncrementalMapperOptions& options, MapperState* s) {
  size_t removed = 0;
  for (point3D_t pid : point_ids) {
    auto it = s->rec.points3D.find(pid);
    if (it == s->rec.points3D.end()) continue;
    std::vector<TrackElement> bad;
    for (const TrackElement& el : it->second.track)
      if (!(ReprojectionErrorPx(*s, el.image_id, el.point2D_idx, it->second.xyz) <= options.filter_max_reproj_error_px))
        bad.push_back(el);
    for (const TrackElement& el : bad) {
      if (!s->rec.points3D.count(pid)) break;
      const size_t before = s->rec.points3D.at(pid).track.size();
      DeletePointObservation(s, el.image_id, el.point2D_idx);
      removed += s->rec.points3D.count(pid) ? 1 : before;
    }
    it = s->rec.points3D.find(pid);
    if (it == s->rec.points3D.end()) continue;
    if (MaxTriangulationAngleDeg(*s, it->second) < options.filter_min_tri_angle_deg) {
      removed += it->second.track.size();
      DeletePoint(s, pid);
    }
  }
  return removed;
}

size_t FilterAllPoints(const IncrementalMapperOptions& options, MapperState* s) {
  std::set<point3D_t> ids;
  for (const auto& kv : s->rec.points3D) ids.insert(kv.first);
  return FilterPoints(ids, options, s);
}

}  // namespace psfm
