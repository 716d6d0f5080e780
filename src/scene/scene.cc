#include "scene/scene.h"

#include <algorithm>
#include <limits>

#include "core/check.h"

namespace psfm {

point3D_t AddPoint3D(Reconstruction* rec, const Eigen::Vector3d& xyz, std::vector<TrackElement> track) {
  const point3D_t id = rec->next_point3D_id++;
  for (const auto& el : track) {
    auto it = rec->images.find(el.image_id);
    PSFM_CHECK_MSG(it != rec->images.end(), "image " << el.image_id);
    PSFM_CHECK(el.point2D_idx < it->second.points2D.size());
    Point2D& p2 = it->second.points2D[el.point2D_idx];
    PSFM_CHECK_MSG(!p2.HasPoint3D(), "image " << el.image_id << " point " << el.point2D_idx << " already used");
    p2.point3D_id = id;
  }
  Point3D& p = rec->points3D[id];
  p.xyz = xyz;
  p.track = std::move(track);
  return id;
}

void AddObservation(Reconstruction* rec, point3D_t point3D_id, const TrackElement& el) {
  auto pit = rec->points3D.find(point3D_id);
  PSFM_CHECK(pit != rec->points3D.end());
  Image& image = rec->images.at(el.image_id);
  PSFM_CHECK(el.point2D_idx < image.points2D.size());
  PSFM_CHECK(!image.points2D[el.point2D_idx].HasPoint3D());
  image.points2D[el.point2D_idx].point3D_id = point3D_id;
  pit->second.track.push_back(el);
}

bool DeleteObservation(Reconstruction* rec, image_t image_id, point2D_t point2D_idx) {
  Image& image = rec->images.at(image_id);
  Point2D& p2 = image.points2D.at(point2D_idx);
  if (!p2.HasPoint3D()) return false;
  const point3D_t id = p2.point3D_id;
  Point3D& p = rec->points3D.at(id);
  if (p.track.size() <= 2) {
    DeletePoint3D(rec, id);
    return true;
  }
  p2.point3D_id = kInvalidPoint3DId;
  auto& t = p.track;
  t.erase(std::remove(t.begin(), t.end(), TrackElement{image_id, point2D_idx}), t.end());
  return false;
}

void DeletePoint3D(Reconstruction* rec, point3D_t point3D_id) {
  auto it = rec->points3D.find(point3D_id);
  if (it == rec->points3D.end()) return;
  for (const auto& el : it->second.track) {
    auto iit = rec->images.find(el.image_id);
    if (iit != rec->images.end() && el.point2D_idx < iit->second.points2D.size()) {
      Point2D& p2 = iit->second.points2D[el.point2D_idx];
      if (p2.point3D_id == point3D_id) p2.point3D_id = kInvalidPoint3DId;
    }
  }
  rec->points3D.erase(it);
}

point3D_t MergePoints3D(Reconstruction* rec, point3D_t a, point3D_t b) {
  if (a == b) return a;
  Point3D& pa = rec->points3D.at(a);
  Point3D pb = rec->points3D.at(b);
  const double na = static_cast<double>(pa.track.size());
  const double nb = static_cast<double>(pb.track.size());
  pa.xyz = (na * pa.xyz + nb * pb.xyz) / std::max(1.0, na + nb);
  rec->points3D.erase(b);
  for (const auto& el : pb.track) {
    Point2D& p2 = rec->images.at(el.image_id).points2D.at(el.point2D_idx);
    p2.point3D_id = a;
    pa.track.push_back(el);
  }
  return a;
}

std::vector<image_t> RegisteredImageIds(const Reconstruction& rec) {
  std::vector<image_t> ids;
  for (const auto& [id, image] : rec.images)
    if (image.registered) ids.push_back(id);
  return ids;
}

size_t NumRegisteredImages(const Reconstruction& rec) {
  size_t n = 0;
  for (const auto& kv : rec.images) n += kv.second.registered;
  return n;
}

size_t NumObservations(const Reconstruction& rec) {
  size_t n = 0;
  for (const auto& kv : rec.points3D) n += kv.second.track.size();
  return n;
}

double ReprojectionErrorPx(const Camera& camera, const Rigid3d& cam_from_world, const Eigen::Vector2d& xy,
                           const Eigen::Vector3d& xyz) {
  Eigen::Vector2d uv;
  if (!ProjectToImage(camera, cam_from_world * xyz, &uv)) return std::numeric_limits<double>::infinity();
  return (uv - xy).norm();
}

double ReprojectionError(const Reconstruction& rec, const Point3D& point, const TrackElement& el) {
  const Image& image = rec.images.at(el.image_id);
  return ReprojectionErrorPx(rec.cameras.at(image.camera_id), image.cam_from_world,
                             image.points2D.at(el.point2D_idx).xy, point.xyz);
}

double UpdateReprojectionErrors(Reconstruction* rec) {
  double sum = 0;
  size_t n = 0;
  for (auto& [id, point] : rec->points3D) {
    double s = 0;
    for (const auto& el : point.track) s += ReprojectionError(*rec, point, el);
    point.error = point.track.empty() ? -1.0 : s / point.track.size();
    sum += s;
    n += point.track.size();
  }
  return n == 0 ? 0.0 : sum / n;
}

double MeanTrackLength(const Reconstruction& rec) {
  if (rec.points3D.empty()) return 0.0;
  return static_cast<double>(NumObservations(rec)) / rec.points3D.size();
}

void TransformReconstruction(const Sim3d& new_from_old, Reconstruction* rec) {
  for (auto& kv : rec->images)
    if (kv.second.registered) kv.second.cam_from_world = TransformPose(new_from_old, kv.second.cam_from_world);
  for (auto& kv : rec->points3D) kv.second.xyz = new_from_old * kv.second.xyz;
}

bool TrackHasImage(const Point3D& point, image_t image_id) {
  for (const TrackElement& el : point.track)
    if (el.image_id == image_id) return true;
  return false;
}

std::vector<point3D_t> SortedPointIds(const Reconstruction& rec) {
  std::vector<point3D_t> ids;
  ids.reserve(rec.points3D.size());
  for (const auto& kv : rec.points3D) ids.push_back(kv.first);
  std::sort(ids.begin(), ids.end());
  return ids;
}

}  // namespace psfm
