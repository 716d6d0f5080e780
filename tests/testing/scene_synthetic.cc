#include "testing/scene_synthetic.h"

#include <cmath>
#include <limits>
#include <map>
#include <random>

#include <Eigen/Geometry>

#include "core/random.h"
#include "geometry/similarity.h"

namespace psfm::testing {

MapperScene MakeMapperScene(const MapperSceneOptions& o) {
  MapperScene scene;
  Rng rng = MakeRng(o.seed);
  std::normal_distribution<double> noise(0, o.noise_px);
  Camera camera = Camera::Pinhole(1, 1000, 800, 900, 900, 499.5, 399.5);
  if (o.distortion) camera.params[kK1] = -0.05, camera.params[kK2] = 0.01, camera.params[kP1] = 1e-4;
  scene.truth.cameras[1] = camera;
  scene.input.cameras[1] = camera;
  // Cameras looking down (-z world): R maps world z-down to camera z-forward.
  Eigen::Matrix3d down;
  down << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  std::normal_distribution<double> jitter(0, 0.02);
  image_t id = 1;
  for (int y = 0; y < o.grid_y; ++y) {
    for (int x = 0; x < o.grid_x; ++x, ++id) {
      Image image;
      image.image_id = id;
      image.camera_id = 1;
      image.name = "img_" + std::to_string(id) + ".jpg";
      image.registered = true;
      const Eigen::Quaterniond q = Eigen::Quaterniond(down) * Eigen::AngleAxisd(jitter(rng), Eigen::Vector3d::UnitX()) *
                                   Eigen::AngleAxisd(jitter(rng), Eigen::Vector3d::UnitY());
      const Eigen::Vector3d center(x * o.spacing_m, y * o.spacing_m, o.height_m + 2 * jitter(rng));
      image.cam_from_world.rotation = q.normalized();
      image.cam_from_world.translation = -(image.cam_from_world.rotation * center);
      scene.truth.images[id] = image;
    }
  }
  const double half = 0.5 * o.height_m * camera.width / camera.fx();
  std::uniform_real_distribution<double> ux(-half, (o.grid_x - 1) * o.spacing_m + half);
  std::uniform_real_distribution<double> uy(-half, (o.grid_y - 1) * o.spacing_m + half);
  std::uniform_real_distribution<double> uz(0, o.relief_m);
  for (auto& [iid, image] : scene.truth.images) {
    scene.input.images[iid] = MapperImage{iid, 1, image.name, {}};
  }
  // Project every point; keep observations inside the image.
  for (int p = 0; p < o.num_points; ++p) {
    const Eigen::Vector3d xyz(ux(rng), uy(rng), uz(rng));
    std::vector<TrackElement> track;
    for (auto& [iid, image] : scene.truth.images) {
      Eigen::Vector2d uv;
      if (!ProjectToImage(camera, image.cam_from_world * xyz, &uv)) continue;
      if (uv.x() < 0 || uv.y() < 0 || uv.x() > camera.width - 1 || uv.y() > camera.height - 1) continue;
      auto& kps = scene.input.images[iid].keypoints;
      const point2D_t idx = static_cast<point2D_t>(kps.size());
      kps.push_back(uv + Eigen::Vector2d(noise(rng), noise(rng)));
      image.points2D.push_back(Point2D{kps.back(), kInvalidPoint3DId});
      track.push_back(TrackElement{iid, idx});
    }
    if (track.size() < 2) continue;  // a single observation stays as unmatched clutter
    const point3D_t pid = scene.truth.next_point3D_id++;
    for (const TrackElement& el : track) scene.truth.images[el.image_id].points2D[el.point2D_idx].point3D_id = pid;
    Point3D& point = scene.truth.points3D[pid];
    point.xyz = xyz;
    point.error = 0;
    point.track = track;
  }
  // Pairwise matches from the true tracks, plus random outliers.
  std::map<std::pair<image_t, image_t>, std::vector<FeatureMatch>> pairs;
  for (const auto& [pid, point] : scene.truth.points3D)
    for (size_t a = 0; a < point.track.size(); ++a)
      for (size_t b = a + 1; b < point.track.size(); ++b)
        pairs[{point.track[a].image_id, point.track[b].image_id}].push_back(
            FeatureMatch{point.track[a].point2D_idx, point.track[b].point2D_idx});
  for (auto& [key, matches] : pairs) {
    if (static_cast<int>(matches.size()) < o.min_pair_matches) continue;
    const size_t n1 = scene.input.images[key.first].keypoints.size();
    const size_t n2 = scene.input.images[key.second].keypoints.size();
    const size_t num_outliers = static_cast<size_t>(o.outlier_ratio * matches.size() / (1 - o.outlier_ratio));
    std::uniform_int_distribution<size_t> r1(0, n1 - 1), r2(0, n2 - 1);
    for (size_t k = 0; k < num_outliers; ++k)
      matches.push_back(FeatureMatch{static_cast<point2D_t>(r1(rng)), static_cast<point2D_t>(r2(rng))});
    scene.input.pairs.push_back(MapperPair{key.first, key.second, matches});
  }
  return scene;
}

double AlignedCenterRmse(const Reconstruction& truth, const Reconstruction& model) {
  std::vector<Eigen::Vector3d> src, dst;
  for (const auto& [id, image] : model.images) {
    auto it = truth.images.find(id);
    if (!image.registered || it == truth.images.end()) continue;
    src.push_back(ProjectionCenter(image.cam_from_world));
    dst.push_back(ProjectionCenter(it->second.cam_from_world));
  }
  if (src.size() < 3) return std::numeric_limits<double>::infinity();
  const auto sim = EstimateSim3d(src, dst);
  if (!sim) return std::numeric_limits<double>::infinity();
  double sum = 0;
  for (size_t i = 0; i < src.size(); ++i) sum += (*sim * src[i] - dst[i]).squaredNorm();
  return std::sqrt(sum / src.size());
}

}  // namespace psfm::testing
