#include "testing/georef_scene.h"

#include <cmath>
#include <random>
#include <utility>

#include <Eigen/Geometry>

#include "core/random.h"
#include "georef/coordinates.h"

namespace psfm::testing {
namespace {

Eigen::Quaterniond SmallRotation(Rng& rng, double sigma_rad) {
  std::normal_distribution<double> n(0.0, sigma_rad);
  const Eigen::Vector3d w(n(rng), n(rng), n(rng));
  if (w.norm() == 0) return Eigen::Quaterniond::Identity();
  return Eigen::Quaterniond(Eigen::AngleAxisd(w.norm(), w.normalized()));
}

Sim3d RandomSimilarity(Rng& rng) {
  std::uniform_real_distribution<double> log_scale(std::log(0.2), std::log(5.0));
  std::normal_distribution<double> n(0.0, 1.0);
  Sim3d sim;
  sim.scale = std::exp(log_scale(rng));
  sim.rotation = Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized();
  sim.translation = 50.0 * Eigen::Vector3d(n(rng), n(rng), n(rng));
  return sim;
}

// Perturbs every registered pose and every point by about noise_px pixels at the ground.
void PerturbModel(double noise_px, double gsd_m, double focal_px, Rng& rng, Reconstruction* rec) {
  std::normal_distribution<double> metric(0.0, noise_px * gsd_m);
  for (auto& [id, image] : rec->images) {
    if (!image.registered) continue;
    const Eigen::Vector3d center =
        ProjectionCenter(image.cam_from_world) + Eigen::Vector3d(metric(rng), metric(rng), metric(rng));
    image.cam_from_world.rotation = (SmallRotation(rng, noise_px / focal_px) * image.cam_from_world.rotation).normalized();
    image.cam_from_world.translation = -(image.cam_from_world.rotation * center);
  }
  for (auto& [id, point] : rec->points3D) point.xyz += Eigen::Vector3d(metric(rng), metric(rng), metric(rng));
}

// Observations of a world point in every ground-truth image that sees it unoccluded.
std::vector<GcpObservation> ObserveGcp(const SyntheticBlock& block, const Eigen::Vector3d& point, double noise_px,
                                       Rng& rng) {
  std::normal_distribution<double> pixel_noise(0.0, noise_px);
  std::vector<GcpObservation> out;
  for (const auto& [id, image] : block.ground_truth.images) {
    const Camera& camera = block.ground_truth.cameras.at(image.camera_id);
    Eigen::Vector2d xy;
    if (!ProjectToImage(camera, image.cam_from_world * point, &xy)) continue;
    if (xy.x() < 0 || xy.y() < 0 || xy.x() > camera.width - 1 || xy.y() > camera.height - 1) continue;
    const Eigen::Vector3d center = ProjectionCenter(image.cam_from_world);
    const auto hit = block.terrain.IntersectRay(center, (point - center).normalized());
    if (!hit || (*hit - point).norm() > 0.05) continue;
    out.push_back({image.name, xy + Eigen::Vector2d(pixel_noise(rng), pixel_noise(rng)), 0});
  }
  return out;
}

}  // namespace

SyntheticBlockOptions GeorefBlockOptions(const GeorefSceneOptions& options) {
  SyntheticBlockOptions block_options;
  block_options.num_images = options.num_images;
  block_options.points_per_image = options.points_per_image;
  block_options.noise_px = options.noise_px;
  block_options.num_threads = 1;
  block_options.seed = options.seed;
  return block_options;
}

GeorefScene MakeGeorefScene(SyntheticBlock block, const GeorefSceneOptions& options) {
  GeorefScene scene;
  scene.block = std::move(block);
  scene.crs_origin = options.crs_origin;
  Rng rng = MakeRng(options.seed, 1);

  // GCPs on a grid over the camera centres' extent (inset so that several images see each).
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(1e300), hi = Eigen::Vector2d::Constant(-1e300);
  for (const auto& [id, image] : scene.block.ground_truth.images) {
    const Eigen::Vector3d c = ProjectionCenter(image.cam_from_world);
    lo = lo.cwiseMin(c.head<2>());
    hi = hi.cwiseMax(c.head<2>());
  }
  scene.gcps.crs = options.crs;
  scene.gcps.source = "synthetic_gcp_list.txt";
  const int n = options.gcp_grid;
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      const double fx = n == 1 ? 0.5 : 0.1 + 0.8 * i / (n - 1), fy = n == 1 ? 0.5 : 0.1 + 0.8 * j / (n - 1);
      const double x = lo.x() + fx * (hi.x() - lo.x()), y = lo.y() + fy * (hi.y() - lo.y());
      const Eigen::Vector3d world(x, y, scene.block.terrain.SurfaceHeight(x, y));
      GroundControlPoint gcp;
      gcp.name = "gcp_" + std::to_string(scene.gcp_world.size() + 1);
      gcp.xyz = world + options.crs_origin;
      gcp.observations = ObserveGcp(scene.block, world, options.noise_px, rng);
      scene.gcp_world.push_back(world);
      scene.gcps.points.push_back(gcp);
    }
  }

  scene.model = scene.block.ground_truth;
  const double focal = scene.block.ground_truth.cameras.begin()->second.MeanFocal();
  PerturbModel(options.model_noise_px, scene.block.gsd_m, focal, rng, &scene.model);
  scene.model_from_world = RandomSimilarity(rng);
  TransformReconstruction(scene.model_from_world, &scene.model);
  return scene;
}

std::vector<std::string> GeorefSpreadControlNames() { return {"gcp_1", "gcp_3", "gcp_8"}; }

std::map<image_t, Eigen::Vector3d> GeorefSimulatedGps(const GeorefScene& scene, const std::string& crs, double sigma_m,
                                                      uint64_t seed) {
  CrsTransformer transformer(crs);
  Rng rng = MakeRng(seed, 2);
  std::normal_distribution<double> noise(0.0, sigma_m);
  std::map<image_t, Eigen::Vector3d> gps;
  for (const auto& [id, image] : scene.block.ground_truth.images) {
    if (!image.registered) continue;
    const Eigen::Vector3d world = ProjectionCenter(image.cam_from_world) + Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    gps[id] = transformer.ToWgs84(world + scene.crs_origin);
  }
  return gps;
}

}  // namespace psfm::testing
