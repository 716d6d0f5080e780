#include "features/guided_candidates.h"

#include <algorithm>
#include <random>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "features/guided_matching.h"

namespace psfm {
namespace {

// Two 1600 x 1200 pinhole views (f = 1000) of random points at depth 4..12, cam2 = R cam1 + t:
// the projections with up to 6 px noise in image 2 (so that many pairs sit near the 4 px bound),
// plus 300 random points in each image.
struct ViewPair {
  std::vector<Eigen::Vector2d> points1, points2;
  Eigen::Matrix3d F;
};

ViewPair MakeViewPair(const Eigen::Matrix3d& R, const Eigen::Vector3d& t, uint64_t seed) {
  std::mt19937 rng(static_cast<unsigned>(seed));
  std::uniform_real_distribution<double> u(-1, 1), depth(4, 12), px(0, 1600), py(0, 1200), noise(-6, 6);
  Eigen::Matrix3d K;
  K << 1000, 0, 800, 0, 1000, 600, 0, 0, 1;
  ViewPair pair;
  const Eigen::Matrix3d tx = (Eigen::Matrix3d() << 0, -t.z(), t.y(), t.z(), 0, -t.x(), -t.y(), t.x(), 0).finished();
  pair.F = K.inverse().transpose() * tx * R * K.inverse();
  while (pair.points1.size() < 1200) {
    const Eigen::Vector3d X = Eigen::Vector3d(0.8 * u(rng), 0.6 * u(rng), 1) * depth(rng);
    const Eigen::Vector3d X2 = R * X + t;
    if (X2.z() <= 0.1) continue;
    pair.points1.push_back((K * X).hnormalized());
    pair.points2.push_back((K * X2).hnormalized() + Eigen::Vector2d(noise(rng), noise(rng)));
  }
  for (int k = 0; k < 300; ++k) {
    pair.points1.emplace_back(px(rng), py(rng));
    pair.points2.emplace_back(px(rng), py(rng));
  }
  return pair;
}

void ExpectSameAsNaive(const std::vector<Eigen::Vector2d>& points1, const std::vector<Eigen::Vector2d>& points2,
                       const GuidedGeometry& geometry, const char* name, size_t min_pairs) {
  std::vector<std::pair<int, int>> fast = GuidedCandidates(points1, points2, geometry, 4.0);
  const std::vector<std::pair<int, int>> naive = GuidedCandidatesNaive(points1, points2, geometry, 4.0);
  // Grouped by the first index: each i's pairs are consecutive.
  std::vector<int> firsts;
  for (size_t k = 0; k < fast.size(); ++k)
    if (k == 0 || fast[k].first != fast[k - 1].first) firsts.push_back(fast[k].first);
  std::vector<int> unique_firsts = firsts;
  std::sort(unique_firsts.begin(), unique_firsts.end());
  EXPECT_EQ(std::unique(unique_firsts.begin(), unique_firsts.end()) - unique_firsts.begin(),
            static_cast<std::ptrdiff_t>(firsts.size()))
      << name;
  std::sort(fast.begin(), fast.end());
  EXPECT_GE(naive.size(), min_pairs) << name;
  EXPECT_EQ(fast, naive) << name;  // exactly the naive scan's pairs, each once
}

TEST(GuidedCandidates, EqualNaiveScanForEveryEpipolePosition) {
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.1, Eigen::Vector3d(0.2, 1, 0.1).normalized()).toRotationMatrix();
  struct Case {
    const char* name;
    Eigen::Matrix3d R;
    Eigen::Vector3d t;
  };
  const Case cases[] = {
      {"rectified: epipole at infinity", I, Eigen::Vector3d(1, 0, 0)},
      {"forward motion: epipole inside image 2", R, Eigen::Vector3d(0.1, 0.05, 1)},
      {"epipole a few image widths away", R, Eigen::Vector3d(1, 0.3, 0.4)},
      {"epipole far away (near-parallel lines)", R, Eigen::Vector3d(1, 0.2, 1e-4)},
      {"diagonal sideways motion", I, Eigen::Vector3d(0.7, 0.7, 0)},
  };
  uint64_t seed = 1;
  for (const Case& c : cases) {
    ViewPair pair = MakeViewPair(c.R, c.t, seed++);
    GuidedGeometry geometry;
    geometry.F = pair.F;
    ExpectSameAsNaive(pair.points1, pair.points2, geometry, c.name, 1000);
    // F not exactly of rank 2 (e.g. a rounded estimate): the lines miss the epipole a little.
    geometry.F(2, 2) += 1e-7 * pair.F.norm();
    ExpectSameAsNaive(pair.points1, pair.points2, geometry, c.name, 1000);
  }
}

TEST(GuidedCandidates, HandMadeCaseAndHomography) {
  // y2 = y1: pairs within 4 px vertically in both images.
  GuidedGeometry geometry;
  geometry.F << 0, 0, 0, 0, 0, -1, 0, 1, 0;
  const std::vector<Eigen::Vector2d> points1 = {{10, 10}, {50, 100}, {300, 200}};
  const std::vector<Eigen::Vector2d> points2 = {{500, 13.9}, {20, 14.1}, {0, 100}, {70, 96}, {1, 500}};
  std::vector<std::pair<int, int>> fast = GuidedCandidates(points1, points2, geometry, 4.0);
  std::sort(fast.begin(), fast.end());
  const std::vector<std::pair<int, int>> expected = {{0, 0}, {1, 2}, {1, 3}};
  EXPECT_EQ(fast, expected);
  EXPECT_EQ(GuidedCandidatesNaive(points1, points2, geometry, 4.0), expected);

  ViewPair pair = MakeViewPair(Eigen::Matrix3d::Identity(), Eigen::Vector3d(1, 0, 0), 9);
  geometry.use_homography = true;
  geometry.H << 0.9, 0.05, 20, -0.04, 1.1, -15, 1e-5, 0, 1;
  for (size_t i = 0; i < 1200; ++i) pair.points2[i] = (geometry.H * pair.points1[i].homogeneous()).hnormalized() +
                                                      (pair.points2[i] - pair.points2[i].array().round().matrix());
  ExpectSameAsNaive(pair.points1, pair.points2, geometry, "homography", 1000);
  geometry.H.setZero();
  EXPECT_TRUE(GuidedCandidates(pair.points1, pair.points2, geometry, 4.0).empty());
}

}  // namespace
}  // namespace psfm
