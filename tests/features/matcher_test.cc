#include "features/matcher.h"

#include <cmath>

#include <gtest/gtest.h>

#include "core/check.h"
#include "features/sift.h"
#include "testing/features_images.h"

namespace psfm {
namespace {

// Fraction of matches whose keypoints agree with the homography within tol_px.
double CorrectFraction(const SiftFeatures& f1, const SiftFeatures& f2, const std::vector<FeatureMatch>& matches,
                       const Eigen::Matrix3d& H, double tol_px) {
  int good = 0;
  for (const FeatureMatch& m : matches) {
    const Keypoint& a = f1.keypoints[m.idx1];
    const Keypoint& b = f2.keypoints[m.idx2];
    const Eigen::Vector3d p = H * Eigen::Vector3d(a.x, a.y, 1);
    if (std::hypot(p.x() / p.z() - b.x, p.y() / p.z() - b.y) < tol_px) ++good;
  }
  return matches.empty() ? 0.0 : static_cast<double>(good) / matches.size();
}

Eigen::Matrix3d TestHomography() {
  // Rotation by 10 degrees, scale 0.9, perspective tilt, shift.
  const double a = 10 * M_PI / 180;
  Eigen::Matrix3d H;
  H << 0.9 * std::cos(a), -0.9 * std::sin(a), 60, 0.9 * std::sin(a), 0.9 * std::cos(a), 10, 1e-4, -5e-5, 1;
  return H;
}

TEST(MatchDescriptors, HomographyWarpedCopyMostlyCorrect) {
  const GrayImage image1 = testing::MakeTexturedImage(480, 360, 3);
  const Eigen::Matrix3d H = TestHomography();
  const GrayImage image2 = testing::WarpImage(image1, H, 480, 360);
  SiftOptions sift;
  sift.max_num_features = 1500;
  const SiftFeatures f1 = ExtractSift(image1, sift), f2 = ExtractSift(image2, sift);
  const FeatureMatchingOptions options;
  const std::vector<FeatureMatch> matches = MatchDescriptors(f1.descriptors, f2.descriptors, options);
  EXPECT_GT(matches.size(), 300u);
  EXPECT_GT(CorrectFraction(f1, f2, matches, H, 3.0), 0.9);
  // Without the mutual check there are at least as many matches.
  FeatureMatchingOptions one_way = options;
  one_way.cross_check = false;
  EXPECT_GE(MatchDescriptors(f1.descriptors, f2.descriptors, one_way).size(), matches.size());
  // Sorted by idx1, each feature used once on both sides.
  std::vector<char> used2(f2.keypoints.size(), 0);
  for (size_t i = 0; i < matches.size(); ++i) {
    if (i > 0) {
      EXPECT_LT(matches[i - 1].idx1, matches[i].idx1);
    }
    EXPECT_EQ(used2[matches[i].idx2]++, 0);
  }
}

TEST(MatchDescriptors, DeterministicForSeedAndSeedMattersOnlyForFlann) {
  const GrayImage image1 = testing::MakeTexturedImage(320, 240, 4);
  const GrayImage image2 = testing::WarpImage(image1, TestHomography(), 320, 240);
  const SiftFeatures f1 = ExtractSift(image1, SiftOptions()), f2 = ExtractSift(image2, SiftOptions());
  FeatureMatchingOptions flann;
  flann.engine = MatcherEngine::kFlann;
  flann.num_checks = 16;  // approximate search: the trees matter
  std::vector<std::vector<FeatureMatch>> by_seed;
  for (uint64_t seed : {0u, 1u, 2u}) {
    flann.seed = seed;
    const auto a = MatchDescriptors(f1.descriptors, f2.descriptors, flann);
    const auto b = MatchDescriptors(f1.descriptors, f2.descriptors, flann);
    EXPECT_EQ(a, b) << "seed " << seed;
    by_seed.push_back(a);
  }
  // The seed reaches the trees: some other seed gives other approximate matches.
  EXPECT_TRUE(by_seed[1] != by_seed[0] || by_seed[2] != by_seed[0]);
  // The exact engine does not depend on the seed.
  FeatureMatchingOptions exact;
  exact.seed = 0;
  const auto e0 = MatchDescriptors(f1.descriptors, f2.descriptors, exact);
  exact.seed = 5;
  EXPECT_EQ(MatchDescriptors(f1.descriptors, f2.descriptors, exact), e0);
}

TEST(MatchDescriptors, UnrelatedImagesFewMatches) {
  const SiftFeatures f1 = ExtractSift(testing::MakeTexturedImage(320, 240, 5), SiftOptions());
  const SiftFeatures f2 = ExtractSift(testing::MakeTexturedImage(320, 240, 6), SiftOptions());
  const auto matches = MatchDescriptors(f1.descriptors, f2.descriptors, FeatureMatchingOptions());
  EXPECT_LT(matches.size(), 0.05 * std::min(f1.keypoints.size(), f2.keypoints.size()));
}

TEST(MatchDescriptors, ExactRatioAndDistanceOnHandMadeDescriptors) {
  // Query 0 is closest to database row 0 (distance 10) with a second neighbour (row 3) at 40: passes
  // ratio 0.8. Query 1 is at 50 from row 1 and 55 from row 2: ratio 0.91 fails the test.
  Descriptors d1 = Descriptors::Zero(2, 128), d2 = Descriptors::Zero(4, 128);
  d1(0, 0) = 200;
  d2(0, 0) = 210;
  d2(3, 0) = 160;
  d1(1, 5) = 100;
  d2(1, 5) = 100;
  d2(1, 6) = 50;
  d2(2, 5) = 100;
  d2(2, 7) = 55;
  FeatureMatchingOptions options;
  options.cross_check = false;
  for (MatcherEngine engine : {MatcherEngine::kExact, MatcherEngine::kFlann}) {
    options.engine = engine;
    options.max_distance = 0.7;
    options.num_checks = 1000;
    EXPECT_EQ(MatchDescriptors(d1, d2, options), (std::vector<FeatureMatch>{{0, 0}}));
    options.max_distance = 5.0 / 512;  // nearest distance 10 (uint8) > 5
    EXPECT_TRUE(MatchDescriptors(d1, d2, options).empty());
  }
  // Fewer than two features on a side: no matches, no crash.
  EXPECT_TRUE(MatchDescriptors(d1.topRows(1), d2, FeatureMatchingOptions()).empty());
  EXPECT_TRUE(MatchDescriptors(Descriptors(0, 128), d2, FeatureMatchingOptions()).empty());
}

TEST(FeatureMatchingOptions, CheckNamesField) {
  FeatureMatchingOptions options;
  options.max_ratio = 1.5;
  try {
    options.Check();
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("max_ratio"), std::string::npos);
  }
  EXPECT_EQ(ParseMatcherEngine("flann"), MatcherEngine::kFlann);
  EXPECT_EQ(ParseMatcherEngine(MatcherEngineName(MatcherEngine::kExact)), MatcherEngine::kExact);
  EXPECT_THROW(ParseMatcherEngine("gpu"), InputError);
}

}  // namespace
}  // namespace psfm
