#include "synth/overlap.h"

#include <algorithm>
#include <mutex>

#include <Eigen/Geometry>

#include "core/thread_pool.h"
#include "geometry/camera.h"

namespace psfm {
namespace {

constexpr double kVisibilityToleranceM = 0.05;

// The first surface hits of image i's grid rays (misses left out).
std::vector<Eigen::Vector3d> GridHits(const Survey& survey, const TerrainRenderer& renderer, size_t i, int grid_x,
                                      int grid_y) {
  const Camera& camera = survey.camera;
  const Rigid3d& pose = survey.plan.images[i].cam_from_world;
  const Eigen::Vector3d center = ProjectionCenter(pose);
  std::vector<Eigen::Vector3d> hits;
  for (int gy = 0; gy < grid_y; ++gy) {
    for (int gx = 0; gx < grid_x; ++gx) {
      const Eigen::Vector2d uv((gx + 0.5) * camera.width / grid_x, (gy + 0.5) * camera.height / grid_y);
      const Eigen::Vector3d ray = pose.rotation.inverse() * ImageToNormalized(camera, uv).homogeneous();
      if (const std::optional<RayHit> hit = renderer.CastRay(center, ray)) hits.push_back(hit->point);
    }
  }
  return hits;
}

double VisibleShare(const Survey& survey, const TerrainRenderer& renderer, const std::vector<Eigen::Vector3d>& hits,
                    size_t j) {
  if (hits.empty()) return 0;
  int seen = 0;
  Eigen::Vector2d pixel;
  for (const Eigen::Vector3d& x : hits)
    seen += renderer.IsVisible(survey.camera, survey.plan.images[j].cam_from_world, x, 0, kVisibilityToleranceM,
                               &pixel);
  return static_cast<double>(seen) / hits.size();
}

}  // namespace

double RenderedOverlap(const Survey& survey, const TerrainRenderer& renderer, size_t i, size_t j, int grid_x,
                       int grid_y) {
  return VisibleShare(survey, renderer, GridHits(survey, renderer, i, grid_x, grid_y), j);
}

std::vector<OverlapPair> OverlappingPairs(const Survey& survey, const TerrainRenderer& renderer, double min_overlap,
                                          int num_threads) {
  const size_t n = survey.plan.images.size();
  std::vector<std::vector<Eigen::Vector3d>> hits(n);
  std::vector<Eigen::AlignedBox2d> boxes(n);
  ParallelFor(0, n, num_threads, [&](size_t i) {
    hits[i] = GridHits(survey, renderer, i, 16, 12);
    for (const Eigen::Vector3d& x : hits[i]) boxes[i].extend(x.head<2>());
    // The grid leaves half a cell at the border: grow the box by a cell's share of its size.
    if (!boxes[i].isEmpty()) {
      const Eigen::Vector2d grow = boxes[i].sizes().cwiseQuotient(Eigen::Vector2d(16, 12));
      boxes[i].extend(boxes[i].min() - grow);
      boxes[i].extend(boxes[i].max() + grow);
    }
  });
  std::vector<std::vector<OverlapPair>> per_image(n);
  ParallelFor(0, n, num_threads, [&](size_t i) {
    for (size_t j = i + 1; j < n; ++j) {
      if (boxes[i].isEmpty() || boxes[j].isEmpty() || !boxes[i].intersects(boxes[j])) continue;
      const double overlap =
          0.5 * (VisibleShare(survey, renderer, hits[i], j) + VisibleShare(survey, renderer, hits[j], i));
      if (overlap >= min_overlap) per_image[i].push_back({i, j, overlap});
    }
  });
  std::vector<OverlapPair> pairs;
  for (const auto& v : per_image) pairs.insert(pairs.end(), v.begin(), v.end());
  return pairs;
}

}  // namespace psfm
