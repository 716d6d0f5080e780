// Guided matching, see guided_matching.h.
#include "features/guided_matching.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/check.h"
#include "features/guided_candidates.h"

namespace psfm {

void GuidedMatchingOptions::Check() const {
  if (!(max_error_px > 0)) throw InputError("GuidedMatchingOptions.max_error_px must be > 0");
  if (!(max_ratio > 0 && max_ratio <= 1)) throw InputError("GuidedMatchingOptions.max_ratio must be in (0, 1]");
  if (!(max_distance > 0)) throw InputError("GuidedMatchingOptions.max_distance must be > 0");
}

namespace {

int SquaredDistance(const uint8_t* a, const uint8_t* b) {
  int sum = 0;
  for (int k = 0; k < 128; ++k) {
    const int d = static_cast<int>(a[k]) - static_cast<int>(b[k]);
    sum += d * d;
  }
  return sum;
}

// Two smallest descriptor distances seen by one feature and the index of the smallest.
struct Nearest {
  int d1 = std::numeric_limits<int>::max(), d2 = std::numeric_limits<int>::max(), index = -1;
  void Add(int d, int j) {
    if (d < d1 || (d == d1 && j < index)) d2 = d1, d1 = d, index = j;
    else if (d < d2) d2 = d;
  }
  // The best index if it passes the distance and ratio tests, else -1.
  int Passing(double max_d2, double ratio2) const {
    if (index < 0 || d1 > max_d2) return -1;
    if (d2 != std::numeric_limits<int>::max() && !(d1 < ratio2 * d2)) return -1;
    return index;
  }
};

}  // namespace

std::vector<FeatureMatch> GuidedMatches(const std::vector<Eigen::Vector2d>& points1, const Descriptors& descriptors1,
                                        const std::vector<Eigen::Vector2d>& points2, const Descriptors& descriptors2,
                                        const GuidedGeometry& geometry, const GuidedMatchingOptions& options) {
  options.Check();
  PSFM_CHECK(points1.size() == static_cast<size_t>(descriptors1.rows()));
  PSFM_CHECK(points2.size() == static_cast<size_t>(descriptors2.rows()));
  std::vector<FeatureMatch> matches;
  if (points1.empty() || points2.empty()) return matches;
  if (geometry.use_homography && std::abs(geometry.H.determinant()) < 1e-12) return matches;
  // Each pair consistent with the geometry once; one distance updates both features' nearest.
  std::vector<Nearest> nearest12(points1.size()), nearest21(points2.size());
  for (const auto& [i, j] : GuidedCandidates(points1, points2, geometry, options.max_error_px)) {
    const int d = SquaredDistance(descriptors1.row(i).data(), descriptors2.row(j).data());
    nearest12[static_cast<size_t>(i)].Add(d, j);
    nearest21[static_cast<size_t>(j)].Add(d, i);
  }
  const double max_d2 = std::pow(options.max_distance * 512.0, 2);  // uint8 RootSIFT rows: norm 512
  const double ratio2 = options.max_ratio * options.max_ratio;
  std::vector<int> best12(points1.size()), best21(points2.size());
  for (size_t i = 0; i < best12.size(); ++i) best12[i] = nearest12[i].Passing(max_d2, ratio2);
  for (size_t j = 0; j < best21.size(); ++j) best21[j] = nearest21[j].Passing(max_d2, ratio2);
  for (size_t i = 0; i < best12.size(); ++i) {
    const int j = best12[i];
    if (j < 0) continue;
    if (options.cross_check && best21[static_cast<size_t>(j)] != static_cast<int>(i)) continue;
    matches.push_back({static_cast<point2D_t>(i), static_cast<point2D_t>(j)});
  }
  return matches;
}

}  // namespace psfm
