#include "testing/parallel_scene.h"

#include <algorithm>
#include <map>
#include <random>

#include "core/random.h"

namespace psfm::testing {

ParallelScene MakeParallelScene(const ParallelSceneOptions& o) {
  ParallelScene scene;
  Reconstruction& gt = scene.ground_truth;
  const Camera camera = Camera::Pinhole(1, 1000, 800, 800, 800, 500, 400);
  gt.cameras[1] = camera;
  scene.input.cameras[1] = camera;
  Rng rng = MakeRng(o.seed);
  std::uniform_real_distribution<double> unit(0, 1);
  std::normal_distribution<double> noise(0, 1);
  Eigen::Matrix3d down;
  down << 1, 0, 0, 0, -1, 0, 0, 0, -1;  // camera looks along -Z, image y along -Y
  image_t next_id = 1;
  for (int j = 0; j < o.grid_y; ++j) {
    for (int i = 0; i < o.grid_x; ++i) {
      Image image;
      image.image_id = next_id++;
      image.camera_id = 1;
      image.name = "img_" + std::to_string(image.image_id) + ".jpg";
      image.registered = true;
      const Eigen::Vector3d center(i * o.spacing_m, j * o.spacing_m, o.height_m);
      image.cam_from_world.rotation = Eigen::Quaterniond(down);
      image.cam_from_world.translation = -(down * center);
      gt.images[image.image_id] = image;
    }
  }
  const double margin = 0.5 * o.spacing_m;
  for (int p = 0; p < o.num_points; ++p) {
    const Eigen::Vector3d xyz(-margin + unit(rng) * ((o.grid_x - 1) * o.spacing_m + 2 * margin),
                              -margin + unit(rng) * ((o.grid_y - 1) * o.spacing_m + 2 * margin),
                              unit(rng) * o.relief_m);
    std::vector<TrackElement> track;
    for (auto& [id, image] : gt.images) {
      Eigen::Vector2d uv;
      if (!ProjectToImage(camera, image.cam_from_world * xyz, &uv)) continue;
      if (uv.x() < 0 || uv.y() < 0 || uv.x() >= camera.width || uv.y() >= camera.height) continue;
      Point2D p2;
      p2.xy = uv;
      image.points2D.push_back(p2);
      track.push_back({id, static_cast<point2D_t>(image.points2D.size() - 1)});
    }
    if (track.size() < 2) {
      for (const auto& el : track) gt.images[el.image_id].points2D.pop_back();
      continue;
    }
    for (const auto& el : track) gt.images[el.image_id].points2D[el.point2D_idx].point3D_id = gt.next_point3D_id;
    Point3D& point = gt.points3D[gt.next_point3D_id++];
    point.xyz = xyz;
    point.track = track;
  }
  for (const auto& [id, image] : gt.images) {
    MapperImage mi;
    mi.image_id = id;
    mi.camera_id = 1;
    mi.name = image.name;
    for (const Point2D& p : image.points2D)
      mi.keypoints.push_back(p.xy + o.noise_px * Eigen::Vector2d(noise(rng), noise(rng)));
    scene.input.images[id] = mi;
  }
  std::map<std::pair<image_t, image_t>, std::vector<FeatureMatch>> pairs;
  std::vector<point3D_t> ids;
  for (const auto& kv : gt.points3D) ids.push_back(kv.first);
  std::sort(ids.begin(), ids.end());
  for (point3D_t id : ids) {
    const auto& track = gt.points3D[id].track;
    for (size_t a = 0; a < track.size(); ++a)
      for (size_t b = a + 1; b < track.size(); ++b)
        pairs[{track[a].image_id, track[b].image_id}].push_back({track[a].point2D_idx, track[b].point2D_idx});
  }
  for (auto& [key, matches] : pairs) {
    if (static_cast<int>(matches.size()) < o.min_pair_matches) continue;
    scene.input.pairs.push_back({key.first, key.second, matches});
  }
  return scene;
}

Reconstruction SubModel(const Reconstruction& rec, const std::vector<image_t>& image_ids) {
  Reconstruction sub;
  sub.cameras = rec.cameras;
  for (image_t id : image_ids) {
    Image image = rec.images.at(id);
    for (Point2D& p : image.points2D) p.point3D_id = kInvalidPoint3DId;
    sub.images[id] = image;
  }
  std::vector<point3D_t> ids;
  for (const auto& kv : rec.points3D) ids.push_back(kv.first);
  std::sort(ids.begin(), ids.end());
  for (point3D_t pid : ids) {
    const Point3D& point = rec.points3D.at(pid);
    std::vector<TrackElement> track;
    for (const auto& el : point.track)
      if (sub.images.count(el.image_id)) track.push_back(el);
    if (track.size() >= 2) AddPoint3D(&sub, point.xyz, track);
  }
  return sub;
}

double MaxCenterDistance(const Reconstruction& a, const Reconstruction& b) {
  double worst = 0;
  for (const auto& [id, image] : a.images) {
    auto it = b.images.find(id);
    if (!image.registered || it == b.images.end() || !it->second.registered) continue;
    worst = std::max(worst, (ProjectionCenter(image.cam_from_world) - ProjectionCenter(it->second.cam_from_world)).norm());
  }
  return worst;
}

}  // namespace psfm::testing
