#include "mapper/mapper_state.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/check.h"
#include "core/thread_pool.h"
#include "geometry/triangulation.h"

namespace psfm {
namespace {

// Updates the counters for one observation (image, feature) gaining (+1) or losing (-1) a point.
void UpdateCounters(MapperState* s, image_t image_id, point2D_t idx, int delta) {
  for (const TrackElement& c : s->graph->FindCorrespondences(image_id, idx)) {
    int& n = s->num_tri_corrs[s->graph->FeatureIndex(c.image_id, c.point2D_idx)];
    const int before = n;
    n += delta;
    PSFM_CHECK(n >= 0);
    if (before == 0 && n > 0) ++s->num_visible[s->graph->ImageIndex(c.image_id)];
    if (before > 0 && n == 0) --s->num_visible[s->graph->ImageIndex(c.image_id)];
  }
}

}  // namespace

std::vector<Eigen::Vector2d> ComputeNormalizedFeatures(const MapperInput& input, const CorrespondenceGraph& graph,
                                                       int num_threads) {
  std::vector<Eigen::Vector2d> normalized(graph.NumFeatures());
  const std::vector<image_t>& ids = graph.ImageIds();
  ParallelFor(0, ids.size(), num_threads, [&](size_t i) {
    const MapperImage& image = input.images.at(ids[i]);
    const Camera& camera = input.cameras.at(image.camera_id);
    const size_t offset = graph.FeatureIndex(ids[i], 0);
    for (size_t f = 0; f < image.keypoints.size(); ++f)
      normalized[offset + f] = ImageToNormalized(camera, image.keypoints[f]);
  });
  return normalized;
}

MapperState MakeMapperState(const MapperInput& input, const CorrespondenceGraph& graph,
                            const std::vector<char>& used, const std::vector<Eigen::Vector2d>& normalized) {
  MapperState s;
  s.input = &input;
  s.graph = &graph;
  s.rec.cameras = input.cameras;
  for (const auto& [id, mi] : input.images) {
    Image& image = s.rec.images[id];
    image.image_id = id;
    image.camera_id = mi.camera_id;
    image.name = mi.name;
    image.points2D.resize(mi.keypoints.size());
    for (size_t k = 0; k < mi.keypoints.size(); ++k) image.points2D[k].xy = mi.keypoints[k];
  }
  s.normalized = normalized;
  s.num_tri_corrs.assign(graph.NumFeatures(), 0);
  const size_t n = graph.ImageIds().size();
  s.num_visible.assign(n, 0);
  s.num_reg_trials.assign(n, 0);
  s.visible_at_last_failure.assign(n, 0);
  s.used = used;
  s.used.resize(n, 0);
  return s;
}

MapperState MakeMapperStateFromModel(const MapperInput& input, const CorrespondenceGraph& graph, Reconstruction rec,
                                     const std::vector<Eigen::Vector2d>& normalized) {
  MapperState s = MakeMapperState(input, graph, {}, normalized);
  for (image_t id : graph.ImageIds())
    PSFM_CHECK(rec.images.count(id) && rec.images.at(id).points2D.size() == graph.NumPoints2D(id));
  s.rec = std::move(rec);
  s.num_registered = NumRegisteredImages(s.rec);
  for (const auto& [id, point] : s.rec.points3D)
    for (const TrackElement& el : point.track)
      if (graph.HasImage(el.image_id)) UpdateCounters(&s, el.image_id, el.point2D_idx, +1);
  return s;
}

void UpdateNormalizedFeatures(const std::set<camera_t>& cameras, int num_threads, MapperState* s) {
  if (cameras.empty()) return;
  const std::vector<image_t>& ids = s->graph->ImageIds();
  ParallelFor(0, ids.size(), num_threads, [&](size_t i) {
    const MapperImage& image = s->input->images.at(ids[i]);
    if (!cameras.count(image.camera_id)) return;
    const Camera& camera = s->rec.cameras.at(image.camera_id);
    const size_t offset = s->graph->FeatureIndex(ids[i], 0);
    for (size_t f = 0; f < image.keypoints.size(); ++f)
      s->normalized[offset + f] = ImageToNormalized(camera, image.keypoints[f]);
  });
}

const Eigen::Vector2d& Normalized(const MapperState& s, image_t image_id, point2D_t idx) {
  return s.normalized[s.graph->FeatureIndex(image_id, idx)];
}

double ReprojectionErrorPx(const MapperState& s, image_t image_id, point2D_t idx, const Eigen::Vector3d& xyz) {
  const Image& image = s.rec.images.at(image_id);
  return ReprojectionErrorPx(s.rec.cameras.at(image.camera_id), image.cam_from_world, image.points2D[idx].xy, xyz);
}

void RegisterImagePose(MapperState* s, image_t image_id, const Rigid3d& cam_from_world) {
  Image& image = s->rec.images.at(image_id);
  PSFM_CHECK(!image.registered);
  image.cam_from_world = cam_from_world;
  image.registered = true;
  ++s->num_registered;
}

void DeregisterImage(MapperState* s, image_t image_id) {
  Image& image = s->rec.images.at(image_id);
  if (!image.registered) return;
  for (point2D_t k = 0; k < image.points2D.size(); ++k)
    if (image.points2D[k].HasPoint3D()) DeletePointObservation(s, image_id, k);
  image.registered = false;
  --s->num_registered;
}

point3D_t AddPointWithTrack(MapperState* s, const Eigen::Vector3d& xyz, const std::vector<TrackElement>& track) {
  const point3D_t id = AddPoint3D(&s->rec, xyz, track);
  for (const TrackElement& el : track) UpdateCounters(s, el.image_id, el.point2D_idx, +1);
  return id;
}

void AddPointObservation(MapperState* s, point3D_t point3D_id, const TrackElement& el) {
  AddObservation(&s->rec, point3D_id, el);
  UpdateCounters(s, el.image_id, el.point2D_idx, +1);
}

void DeletePointObservation(MapperState* s, image_t image_id, point2D_t idx) {
  const point3D_t id = s->rec.images.at(image_id).points2D.at(idx).point3D_id;
  if (id == kInvalidPoint3DId) return;
  if (s->rec.points3D.at(id).track.size() <= 2) {
    DeletePoint(s, id);
    return;
  }
  UpdateCounters(s, image_id, idx, -1);
  DeleteObservation(&s->rec, image_id, idx);
}

void DeletePoint(MapperState* s, point3D_t point3D_id) {
  auto it = s->rec.points3D.find(point3D_id);
  if (it == s->rec.points3D.end()) return;
  for (const TrackElement& el : it->second.track) UpdateCounters(s, el.image_id, el.point2D_idx, -1);
  DeletePoint3D(&s->rec, point3D_id);
}

point3D_t MergePoints(MapperState* s, point3D_t a, point3D_t b) {
  // Observations only move from b to a: the per-feature counters are unchanged.
  return MergePoints3D(&s->rec, a, b);
}

double MaxTriangulationAngleDeg(const MapperState& s, const Point3D& point) {
  std::vector<Eigen::Vector3d> centers;
  centers.reserve(point.track.size());
  for (const TrackElement& el : point.track) centers.push_back(ProjectionCenter(s.rec.images.at(el.image_id).cam_from_world));
  double best = 0;
  for (size_t i = 0; i < centers.size(); ++i)
    for (size_t j = i + 1; j < centers.size(); ++j)
      best = std::max(best, TriangulationAngleDeg(centers[i], centers[j], point.xyz));
  return best;
}

}  // namespace psfm
