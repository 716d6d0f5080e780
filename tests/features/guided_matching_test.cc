#include "features/guided_matching.h"

#include <random>

#include <gtest/gtest.h>

#include "core/check.h"
#include "features/matcher.h"

namespace psfm {
namespace {

// A random RootSIFT-like uint8 row and a noisy copy of it.
Eigen::Matrix<uint8_t, 1, 128> RandomRow(std::mt19937* rng) {
  std::uniform_int_distribution<int> value(0, 90);
  Eigen::Matrix<uint8_t, 1, 128> row;
  for (int k = 0; k < 128; ++k) row[k] = static_cast<uint8_t>(value(*rng));
  return row;
}
Eigen::Matrix<uint8_t, 1, 128> Noisy(const Eigen::Matrix<uint8_t, 1, 128>& row, int amplitude, std::mt19937* rng) {
  std::uniform_int_distribution<int> noise(-amplitude, amplitude);
  Eigen::Matrix<uint8_t, 1, 128> out;
  for (int k = 0; k < 128; ++k) out[k] = static_cast<uint8_t>(std::clamp(row[k] + noise(*rng), 0, 255));
  return out;
}

// Rectified pair: y2 = y1 (F below), x2 = x1 - disparity. Image 1 has n features; image 2 has
// their n matches (descriptor + small noise) and, for the first `num_decoys` of them, a decoy
// with the same descriptor (other noise) placed 40 px off the epipolar line. The decoys defeat
// the global ratio test; the epipolar band excludes them.
struct RectifiedPair {
  std::vector<Eigen::Vector2d> points1, points2;
  Descriptors descriptors1, descriptors2;
  Eigen::Matrix3d F;
};

RectifiedPair MakeRectifiedPair(int n, int num_decoys, uint64_t seed) {
  std::mt19937 rng(static_cast<unsigned>(seed));
  std::uniform_real_distribution<double> coordinate(50, 950), disparity(20, 60);
  RectifiedPair pair;
  pair.F << 0, 0, 0, 0, 0, -1, 0, 1, 0;  // x2^T F x1 = y1 - y2
  pair.descriptors1.resize(n, 128);
  pair.descriptors2.resize(n + num_decoys, 128);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d p(coordinate(rng), coordinate(rng));
    pair.points1.push_back(p);
    pair.points2.push_back(p - Eigen::Vector2d(disparity(rng), 0));
    const auto row = RandomRow(&rng);
    pair.descriptors1.row(i) = row;
    pair.descriptors2.row(i) = Noisy(row, 3, &rng);
  }
  for (int k = 0; k < num_decoys; ++k) {
    pair.points2.push_back(pair.points2[static_cast<size_t>(k)] + Eigen::Vector2d(5, 40));
    pair.descriptors2.row(n + k) = Noisy(pair.descriptors1.row(k), 3, &rng);
  }
  return pair;
}

TEST(GuidedMatches, RecoversMatchesTheGlobalRatioTestDrops) {
  for (uint64_t seed : {1, 2, 3}) {
    const RectifiedPair pair = MakeRectifiedPair(400, 100, seed);
    FeatureMatchingOptions plain;
    const std::vector<FeatureMatch> putative = MatchDescriptors(pair.descriptors1, pair.descriptors2, plain);
    int putative_decoyed = 0;
    for (const FeatureMatch& m : putative) putative_decoyed += m.idx1 < 100 ? 1 : 0;
    EXPECT_EQ(putative_decoyed, 0) << "the decoys must defeat the plain ratio test, seed " << seed;
    EXPECT_EQ(putative.size(), 300u);

    GuidedGeometry geometry;
    geometry.F = pair.F;
    const std::vector<FeatureMatch> guided =
        GuidedMatches(pair.points1, pair.descriptors1, pair.points2, pair.descriptors2, geometry, {});
    ASSERT_EQ(guided.size(), 400u) << "seed " << seed;
    for (size_t i = 0; i < guided.size(); ++i) {
      EXPECT_EQ(guided[i].idx1, i);
      EXPECT_EQ(guided[i].idx2, i);  // the true match, never the decoy
    }
  }
}

TEST(GuidedMatches, AmbiguousCandidatesInsideTheBandAreRejected) {
  // Decoys on the epipolar line (1 px off it) stay ambiguous: the ratio test among the band's
  // candidates rejects exactly those features.
  RectifiedPair pair = MakeRectifiedPair(200, 50, 7);
  for (int k = 0; k < 50; ++k) pair.points2[200 + static_cast<size_t>(k)] = pair.points2[static_cast<size_t>(k)] + Eigen::Vector2d(30, 1);
  GuidedGeometry geometry;
  geometry.F = pair.F;
  const std::vector<FeatureMatch> guided =
      GuidedMatches(pair.points1, pair.descriptors1, pair.points2, pair.descriptors2, geometry, {});
  ASSERT_EQ(guided.size(), 150u);
  for (const FeatureMatch& m : guided) {
    EXPECT_GE(m.idx1, 50u);
    EXPECT_EQ(m.idx1, m.idx2);
  }
}

TEST(GuidedMatches, HomographyTransferWindow) {
  // Image 2 = image 1 scaled by 0.8 and shifted; decoys 30 px from the transfer.
  RectifiedPair pair = MakeRectifiedPair(300, 80, 11);
  Eigen::Matrix3d H;
  H << 0.8, 0, 25, 0, 0.8, -10, 0, 0, 1;
  for (int i = 0; i < 300; ++i) pair.points2[static_cast<size_t>(i)] = (H * pair.points1[static_cast<size_t>(i)].homogeneous()).hnormalized();
  for (int k = 0; k < 80; ++k) pair.points2[300 + static_cast<size_t>(k)] = pair.points2[static_cast<size_t>(k)] + Eigen::Vector2d(30, 0);
  GuidedGeometry geometry;
  geometry.use_homography = true;
  geometry.H = H;
  const std::vector<FeatureMatch> guided =
      GuidedMatches(pair.points1, pair.descriptors1, pair.points2, pair.descriptors2, geometry, {});
  ASSERT_EQ(guided.size(), 300u);
  for (const FeatureMatch& m : guided) EXPECT_EQ(m.idx1, m.idx2);
}

TEST(GuidedMatches, EmptyInputsAndBadOptions) {
  GuidedGeometry geometry;
  geometry.F << 0, 0, 0, 0, 0, -1, 0, 1, 0;
  EXPECT_TRUE(GuidedMatches({}, Descriptors(0, 128), {}, Descriptors(0, 128), geometry, {}).empty());
  GuidedMatchingOptions bad;
  bad.max_error_px = 0;
  EXPECT_THROW(GuidedMatches({}, Descriptors(0, 128), {}, Descriptors(0, 128), geometry, bad), InputError);
}

}  // namespace
}  // namespace psfm
