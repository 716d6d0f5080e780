#include "testing/retrieval_synthetic.h"

#include <algorithm>
#include <cmath>

#include "core/random.h"

namespace psfm::testing {

Eigen::Matrix<uint8_t, 1, 128> RandomRootSiftDescriptor(uint64_t seed, uint64_t index) {
  Rng rng = MakeRng(seed, index);
  std::exponential_distribution<double> e(1.0);
  Eigen::Matrix<double, 1, 128> v;
  for (int k = 0; k < 128; ++k) v[k] = e(rng) * e(rng);
  v /= v.sum();
  Eigen::Matrix<uint8_t, 1, 128> d;
  for (int k = 0; k < 128; ++k) d[k] = static_cast<uint8_t>(std::min(255.0, std::round(512 * std::sqrt(v[k]))));
  return d;
}

RetrievalScene MakeRetrievalScene(const RetrievalSceneOptions& o) {
  RetrievalScene scene;
  Rng rng = MakeRng(o.seed, 0);
  // Scene points over the union of footprints; footprint of image (c, r) is centred at (c, r).
  const double half = o.footprint / 2;
  const double x0 = -half, x1 = o.grid_cols - 1 + half, y0 = -half, y1 = o.grid_rows - 1 + half;
  const double density = o.points_per_footprint / (o.footprint * o.footprint);
  const int num_points = static_cast<int>(density * (x1 - x0) * (y1 - y0));
  std::uniform_real_distribution<double> ux(x0, x1), uy(y0, y1), uscale(1.0, 20.0);
  std::vector<Eigen::Vector2d> points(num_points);
  for (auto& p : points) p = {ux(rng), uy(rng)};
  std::normal_distribution<double> noise(0.0, o.noise_sigma);
  uint64_t clutter_index = 1000000;
  std::vector<std::vector<int>> seen(o.grid_cols * o.grid_rows);
  for (int r = 0; r < o.grid_rows; ++r) {
    for (int c = 0; c < o.grid_cols; ++c) {
      const int i = r * o.grid_cols + c;
      const image_t id = static_cast<image_t>(i + 1);
      std::vector<Eigen::Matrix<uint8_t, 1, 128>> rows;
      std::vector<Keypoint> kps;
      for (int p = 0; p < num_points; ++p) {
        if (std::abs(points[p].x() - c) >= half || std::abs(points[p].y() - r) >= half) continue;
        seen[i].push_back(p);
        Eigen::Matrix<uint8_t, 1, 128> d = RandomRootSiftDescriptor(o.seed, static_cast<uint64_t>(p));
        for (int k = 0; k < 128; ++k) d[k] = static_cast<uint8_t>(std::clamp(d[k] + noise(rng), 0.0, 255.0));
        rows.push_back(d);
        kps.push_back({static_cast<float>((points[p].x() - c + half) * 1000),
                       static_cast<float>((points[p].y() - r + half) * 1000), static_cast<float>(uscale(rng)), 0});
      }
      const int num_clutter = static_cast<int>(o.clutter_fraction * rows.size());
      for (int k = 0; k < num_clutter; ++k) {
        rows.push_back(RandomRootSiftDescriptor(o.seed, clutter_index++));
        kps.push_back({500, 500, static_cast<float>(uscale(rng)), 0});
      }
      Descriptors desc(static_cast<Eigen::Index>(rows.size()), 128);
      for (size_t k = 0; k < rows.size(); ++k) desc.row(static_cast<Eigen::Index>(k)) = rows[k];
      scene.image_ids.push_back(id);
      scene.keypoints.push_back(std::move(kps));
      scene.descriptors.push_back(std::move(desc));
    }
  }
  for (size_t i = 0; i < seen.size(); ++i) {
    for (size_t j = i + 1; j < seen.size(); ++j) {
      std::vector<int> common;
      std::set_intersection(seen[i].begin(), seen[i].end(), seen[j].begin(), seen[j].end(),
                            std::back_inserter(common));
      if (!common.empty()) scene.overlapping.emplace(scene.image_ids[i], scene.image_ids[j]);
    }
  }
  return scene;
}

}  // namespace psfm::testing
