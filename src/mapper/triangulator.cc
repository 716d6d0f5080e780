#include "mapper/triangulator.h"

#include <algorithm>
#include <limits>
#include <optional>

#include "geometry/triangulation.h"

namespace psfm {
namespace {

// Tries to continue an existing track with (image_id, idx); returns true if added.
bool ContinueTrack(image_t image_id, point2D_t idx, const IncrementalMapperOptions& options, MapperState* s) {
  double best_error = options.tri_max_error_px;
  point3D_t best = kInvalidPoint3DId;
  for (const TrackElement& c : s->graph->FindCorrespondences(image_id, idx)) {
    const Image& other = s->rec.images.at(c.image_id);
    if (!other.registered) continue;
    const point3D_t pid = other.points2D[c.point2D_idx].point3D_id;
    if (pid == kInvalidPoint3DId || pid == best || TrackHasImage(s->rec.points3D.at(pid), image_id)) continue;
    const double e = ReprojectionErrorPx(*s, image_id, idx, s->rec.points3D.at(pid).xyz);
    if (e < best_error) {
      best_error = e;
      best = pid;
    }
  }
  if (best == kInvalidPoint3DId) return false;
  AddPointObservation(s, best, TrackElement{image_id, idx});
  return true;
}

TriangulationView View(const MapperState& s, const TrackElement& el) {
  const Image& image = s.rec.images.at(el.image_id);
  return TriangulationView{image.cam_from_world, &s.rec.cameras.at(image.camera_id), image.points2D[el.point2D_idx].xy,
                           Normalized(s, el.image_id, el.point2D_idx)};
}

// New point from (image_id, idx) and its matches in registered images without a point.
bool CreatePoint(image_t image_id, point2D_t idx, const IncrementalMapperOptions& options, MapperState* s) {
  std::vector<TrackElement> others;
  for (const TrackElement& c : s->graph->FindCorrespondences(image_id, idx)) {
    const Image& other = s->rec.images.at(c.image_id);
    if (!other.registered || other.points2D[c.point2D_idx].HasPoint3D() || c.image_id == image_id) continue;
    if (!others.empty() && others.back().image_id == c.image_id) continue;  // one view per image
    others.push_back(c);
  }
  if (others.empty()) return false;
  const TrackElement self{image_id, idx};
  std::vector<TrackElement> track_views = {self};
  track_views.insert(track_views.end(), others.begin(), others.end());
  std::vector<TriangulationView> views;
  for (const TrackElement& v : track_views) views.push_back(View(*s, v));
  std::optional<Eigen::Vector3d> xyz = TriangulateViews(views, options);
  auto fits_all = [&](const Eigen::Vector3d& x) {
    return std::all_of(views.begin(), views.end(), [&](const TriangulationView& v) { return ViewFits(v, x, options); });
  };
  if (!xyz || !fits_all(*xyz)) {
    // Outlier matches: fall back to the first two-view solution that fits both views.
    xyz.reset();
    for (size_t k = 1; k < views.size() && !xyz; ++k) xyz = TriangulatePair(views[0], views[k], options);
    if (!xyz) return false;
  }
  std::vector<TrackElement> track;
  for (size_t k = 0; k < views.size(); ++k)
    if (ViewFits(views[k], *xyz, options)) track.push_back(track_views[k]);
  if (track.size() < 2 || !(track[0] == self)) return false;
  AddPointWithTrack(s, *xyz, track);
  return true;
}

// Merges b into a if the merged point fits every observation and no image sees both. The merged
// point is the track-weighted mean of the two (COLMAP's rule), else the longer track's point,
// else the shorter one's: a two-view point with a poor depth (common where clusters meet, and
// where a short track was started before its long twin reached the image) drags the mean off the
// long track's rays, while the long track's point fits the short track's observations. On the
// 780-image oblique block this left 182 true points split in two instead of 2,087, centre RMSE
// 0.1501 -> 0.1494 GSD, +2.6% CPU (session 19, README).
bool TryMerge(point3D_t a, point3D_t b, const IncrementalMapperOptions& options, MapperState* s) {
  const Point3D& pa = s->rec.points3D.at(a);
  const Point3D& pb = s->rec.points3D.at(b);
  for (const TrackElement& ea : pa.track)
    for (const TrackElement& eb : pb.track)
      if (ea.image_id == eb.image_id) return false;
  auto fits = [&](const Eigen::Vector3d& x) {
    for (const Point3D* p : {&pa, &pb})
      for (const TrackElement& el : p->track)
        if (ReprojectionErrorPx(*s, el.image_id, el.point2D_idx, x) > options.tri_max_error_px) return false;
    return true;
  };
  const double na = pa.track.size(), nb = pb.track.size();
  const Point3D& longer = na >= nb ? pa : pb;
  const Point3D& shorter = na >= nb ? pb : pa;
  const Eigen::Vector3d mean = (na * pa.xyz + nb * pb.xyz) / (na + nb);
  std::optional<Eigen::Vector3d> merged;
  for (const Eigen::Vector3d& candidate : {mean, longer.xyz, shorter.xyz})
    if (fits(candidate)) {
      merged = candidate;
      break;
    }
  if (!merged) return false;
  MergePoints(s, a, b);
  s->rec.points3D.at(a).xyz = *merged;
  return true;
}

}  // namespace

std::optional<Eigen::Vector3d> TriangulateViews(const std::vector<TriangulationView>& views,
                                                const IncrementalMapperOptions& options) {
  TriangulationOptions tri;
  tri.min_angle_deg = options.filter_min_tri_angle_deg;
  std::vector<Rigid3d> poses;
  std::vector<Eigen::Vector2d> points;
  for (const TriangulationView& v : views) {
    poses.push_back(v.cam_from_world);
    points.push_back(v.normalized);
  }
  return TriangulatePoint(poses, points, tri);
}

bool ViewFits(const TriangulationView& view, const Eigen::Vector3d& xyz, const IncrementalMapperOptions& options) {
  return ReprojectionErrorPx(*view.camera, view.cam_from_world, view.xy, xyz) <= options.tri_max_error_px;
}

std::optional<Eigen::Vector3d> TriangulatePair(const TriangulationView& a, const TriangulationView& b,
                                               const IncrementalMapperOptions& options) {
  const std::optional<Eigen::Vector3d> xyz = TriangulateViews({a, b}, options);
  if (xyz && ViewFits(a, *xyz, options) && ViewFits(b, *xyz, options)) return xyz;
  return std::nullopt;
}

TriangulationReport TriangulateImage(image_t image_id, const IncrementalMapperOptions& options, MapperState* s) {
  TriangulationReport report;
  const size_t n = s->rec.images.at(image_id).points2D.size();
  for (point2D_t k = 0; k < n; ++k) {
    if (s->rec.images.at(image_id).points2D[k].HasPoint3D()) continue;
    if (s->graph->NumCorrespondences(image_id, k) == 0) continue;
    if (ContinueTrack(image_id, k, options, s)) {
      ++report.num_continued;
    } else if (CreatePoint(image_id, k, options, s)) {
      ++report.num_created;
    }
  }
  return report;
}

TriangulationReport CompleteAndMergeTracks(const std::set<point3D_t>& point_ids, const IncrementalMapperOptions& options,
                                           MapperState* s) {
  TriangulationReport report;
  for (point3D_t pid : point_ids) {
    if (!s->rec.points3D.count(pid)) continue;
    // Iterate over a snapshot: the track grows while we complete it.
    const std::vector<TrackElement> track = s->rec.points3D.at(pid).track;
    for (const TrackElement& el : track) {
      for (const TrackElement& c : s->graph->FindCorrespondences(el.image_id, el.point2D_idx)) {
        if (!s->rec.points3D.count(pid)) break;
        const Image& other = s->rec.images.at(c.image_id);
        if (!other.registered) continue;
        const point3D_t other_pid = other.points2D[c.point2D_idx].point3D_id;
        if (other_pid == pid) continue;
        if (other_pid == kInvalidPoint3DId) {
          if (TrackHasImage(s->rec.points3D.at(pid), c.image_id)) continue;
          if (ReprojectionErrorPx(*s, c.image_id, c.point2D_idx, s->rec.points3D.at(pid).xyz) >
              options.tri_max_error_px)
            continue;
          AddPointObservation(s, pid, c);
          ++report.num_continued;
        } else if (TryMerge(pid, other_pid, options, s)) {
          ++report.num_merged;
        }
      }
    }
  }
  return report;
}

TriangulationReport RetriangulateAll(const IncrementalMapperOptions& options, MapperState* s) {
  TriangulationReport total;
  for (image_t id : RegisteredImageIds(s->rec)) {
    const TriangulationReport r = TriangulateImage(id, options, s);
    total.num_created += r.num_created;
    total.num_continued += r.num_continued;
  }
  return total;
}

}  // namespace psfm
