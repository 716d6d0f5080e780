#include "retrieval/gps_pairs.h"

#include <algorithm>
#include <numeric>

#include "core/check.h"
#include "core/thread_pool.h"
#include "geometry/geodesy.h"
#include "retrieval/pair_selection.h"

namespace psfm {

void GpsPairOptions::Check() const {
  if (num_neighbors < 1) throw InputError("GpsPairOptions.num_neighbors must be >= 1");
  if (!(radius_ratio >= 0)) throw InputError("GpsPairOptions.radius_ratio must be >= 0");
  if (!(max_distance_m >= 0)) throw InputError("GpsPairOptions.max_distance_m must be >= 0");
}

ImagePairList GpsNeighborPairs(const std::vector<image_t>& image_ids, const std::vector<Eigen::Vector3d>& enu,
                               const GpsPairOptions& options, double* radius_m) {
  options.Check();
  PSFM_CHECK(image_ids.size() == enu.size());
  const size_t n = image_ids.size();
  if (radius_m != nullptr) *radius_m = 0;
  if (n < 2) return {};
  const size_t k = std::min(static_cast<size_t>(options.num_neighbors), n - 1);
  auto dist2 = [&](size_t i, size_t j) {
    const Eigen::Vector3d d = enu[i] - enu[j];
    return options.use_altitude ? d.squaredNorm() : d.head<2>().squaredNorm();
  };
  // Brute force, O(N^2) distances (~1 s for 20,000 images on one core); per image the sorted
  // (squared distance, index) list of its k nearest and the distance to the k-th.
  std::vector<std::vector<size_t>> nearest(n);
  std::vector<double> kth(n, 0);
  ParallelFor(0, n, options.num_threads, [&](size_t i) {
    std::vector<std::pair<double, size_t>> d;
    d.reserve(n - 1);
    for (size_t j = 0; j < n; ++j)
      if (j != i) d.emplace_back(dist2(i, j), j);
    std::nth_element(d.begin(), d.begin() + (k - 1), d.end());
    std::sort(d.begin(), d.begin() + k);
    for (size_t m = 0; m < k; ++m) nearest[i].push_back(d[m].second);
    kth[i] = std::sqrt(d[k - 1].first);
  });
  double radius = options.max_distance_m;
  if (radius <= 0 && options.radius_ratio > 0) {
    std::vector<double> sorted = kth;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    radius = options.radius_ratio * sorted[sorted.size() / 2];
  }
  if (radius_m != nullptr) *radius_m = radius;
  std::vector<ImagePairList> per_image(n);
  ParallelFor(0, n, options.num_threads, [&](size_t i) {
    for (size_t j : nearest[i]) per_image[i].emplace_back(image_ids[i], image_ids[j]);
    if (radius > 0) {
      const double r2 = radius * radius;
      for (size_t j = i + 1; j < n; ++j)
        if (dist2(i, j) <= r2) per_image[i].emplace_back(image_ids[i], image_ids[j]);
    }
  });
  ImagePairList pairs;
  for (const auto& list : per_image) pairs.insert(pairs.end(), list.begin(), list.end());
  NormalizePairs(&pairs);
  return pairs;
}

GpsPairReport SelectGpsPairs(const Database& database, const GpsPairOptions& options) {
  options.Check();
  GpsPairReport report;
  std::vector<image_t> ids;
  std::vector<Eigen::Vector3d> lla;
  for (const ImageRecord& image : database.ReadAllImages()) {
    ++report.num_images;
    if (!image.HasGpsPrior()) continue;
    ids.push_back(image.image_id);
    lla.push_back(image.gps_prior);
  }
  report.num_images_with_gps = ids.size();
  report.pairs = GpsNeighborPairs(ids, Wgs84ToEnuAtMean(lla), options, &report.radius_m);
  return report;
}

size_t CountImagesWithGps(const Database& database) {
  size_t count = 0;
  for (const ImageRecord& image : database.ReadAllImages()) count += image.HasGpsPrior();
  return count;
}

}  // namespace psfm
