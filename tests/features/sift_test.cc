#include "features/sift.h"

#include <cmath>
#include <vector>
#include <iostream>
#include <algorithm>
#include <map>
#include <set>
#include <tuple>

#include <gtest/gtest.h>

#include "core/check.h"
#include "testing/features_images.h"

namespace psfm {
namespace {

TEST(RootSiftToUint8, HandMadeDescriptorExact) {
  Eigen::Matrix<float, Eigen::Dynamic, 128, Eigen::RowMajor> sift =
      Eigen::Matrix<float, Eigen::Dynamic, 128, Eigen::RowMajor>::Zero(2, 128);
  // Row 0: L1 norm 16 -> values 4/16, 9/16, 3/16 -> sqrt 0.5, 0.75, 0.4330 -> *512.
  sift(0, 0) = 4;
  sift(0, 1) = 9;
  sift(0, 2) = 3;
  // Row 1: a single bin -> sqrt(1) * 512 = 512, clipped to 255. Row sums use |v|.
  sift(1, 7) = 100;
  const Descriptors d = RootSiftToUint8(sift);
  EXPECT_EQ(d(0, 0), 255);  // 256 clipped
  EXPECT_EQ(d(0, 1), 255);  // 384 clipped
  EXPECT_EQ(d(0, 2), static_cast<uint8_t>(std::round(512 * std::sqrt(3.0 / 16))));  // 222
  EXPECT_EQ(d(0, 2), 222);
  EXPECT_EQ(d(0, 3), 0);
  EXPECT_EQ(d(1, 7), 255);
  // A typical spread descriptor: 128 equal bins -> sqrt(1/128) * 512 = 45.25 -> 45.
  Eigen::Matrix<float, Eigen::Dynamic, 128, Eigen::RowMajor> flat =
      Eigen::Matrix<float, Eigen::Dynamic, 128, Eigen::RowMajor>::Constant(1, 128, 0.3f);
  const Descriptors f = RootSiftToUint8(flat);
  for (int c = 0; c < 128; ++c) EXPECT_EQ(f(0, c), 45);
  // Zero rows stay zero.
  EXPECT_EQ(RootSiftToUint8(Eigen::Matrix<float, Eigen::Dynamic, 128, Eigen::RowMajor>::Zero(1, 128)).sum(), 0);
}

// Distinct keypoint locations (x, y, scale) of a feature set.
size_t NumLocations(const SiftFeatures& f) {
  std::set<std::tuple<float, float, float>> locations;
  for (const Keypoint& k : f.keypoints) locations.emplace(k.x, k.y, k.scale);
  return locations.size();
}

TEST(ExtractSift, TexturedImageSortedByScale) {
  const GrayImage image = testing::MakeTexturedImage(480, 360, 1);
  SiftOptions options;
  options.max_num_features = 500;
  options.max_num_orientations = 0;  // every descriptor counts
  const SiftFeatures f = ExtractSift(image, options);
  ASSERT_EQ(f.keypoints.size(), 500u);
  ASSERT_EQ(f.descriptors.rows(), 500);
  for (size_t i = 1; i < f.keypoints.size(); ++i) EXPECT_GE(f.keypoints[i - 1].scale, f.keypoints[i].scale);
  for (const Keypoint& k : f.keypoints) {
    EXPECT_GE(k.x, -1);
    EXPECT_LE(k.x, 480);
    EXPECT_GE(k.y, -1);
    EXPECT_LE(k.y, 360);
  }
  // RootSIFT rows have L2 norm ~512 before clipping (slightly less after).
  for (int r = 0; r < 10; ++r) {
    const double norm = f.descriptors.row(r).cast<double>().norm();
    EXPECT_GT(norm, 400);
    EXPECT_LT(norm, 520);
  }
  // The cap keeps the largest scales: an uncapped run's first 500 are the same features.
  options.max_num_features = 100000;
  const SiftFeatures all = ExtractSift(image, options);
  ASSERT_GT(all.keypoints.size(), 500u);
  EXPECT_EQ(all.keypoints[499].scale, f.keypoints[499].scale);
  EXPECT_EQ(all.keypoints[0].x, f.keypoints[0].x);
}

TEST(ExtractSift, CapsLocationsAndKeepsTwoOrientations) {
  // COLMAP's rule (the default): max_num_features locations, each with up to 2 orientations.
  const GrayImage image = testing::MakeTexturedImage(480, 360, 1);
  SiftOptions options;
  options.max_num_features = 500;
  const SiftFeatures two = ExtractSift(image, options);
  EXPECT_EQ(NumLocations(two), 500u);
  EXPECT_GT(two.keypoints.size(), 500u);   // some locations have a second orientation
  EXPECT_LE(two.keypoints.size(), 1000u);
  ASSERT_EQ(static_cast<size_t>(two.descriptors.rows()), two.keypoints.size());
  std::map<std::tuple<float, float, float>, int> per_location;
  for (const Keypoint& k : two.keypoints) ++per_location[{k.x, k.y, k.scale}];
  for (const auto& [loc, n] : per_location) EXPECT_LE(n, 2);
  for (size_t i = 1; i < two.keypoints.size(); ++i) EXPECT_GE(two.keypoints[i - 1].scale, two.keypoints[i].scale);
  // One orientation: exactly the 500 locations, one descriptor each.
  options.max_num_orientations = 1;
  const SiftFeatures one = ExtractSift(image, options);
  EXPECT_EQ(one.keypoints.size(), 500u);
  EXPECT_EQ(NumLocations(one), 500u);
  // The same locations either way.
  std::set<std::tuple<float, float, float>> a, b;
  for (const Keypoint& k : two.keypoints) a.emplace(k.x, k.y, k.scale);
  for (const Keypoint& k : one.keypoints) b.emplace(k.x, k.y, k.scale);
  EXPECT_EQ(a, b);
}

TEST(ExtractSift, DownscalingMapsKeypointsBack) {
  // A 2x upsampled image downscaled back by max_image_size finds the features of the original
  // at twice the coordinates (pixel-centre convention) and twice the scale.
  const GrayImage small = testing::MakeTexturedImage(320, 240, 2);
  const GrayImage big = testing::WarpImage(small, (Eigen::Matrix3d() << 2, 0, 0.5, 0, 2, 0.5, 0, 0, 1).finished(),
                                           640, 480);
  SiftOptions options;
  options.max_num_features = 300;
  const SiftFeatures ref = ExtractSift(small, options);
  options.max_image_size = 320;
  const SiftFeatures down = ExtractSift(big, options);
  ASSERT_GT(down.keypoints.size(), 100u);
  int close = 0;
  for (const Keypoint& k : down.keypoints) {
    for (const Keypoint& r : ref.keypoints) {
      if (std::hypot(k.x - (2 * r.x + 0.5), k.y - (2 * r.y + 0.5)) < 1.5 && std::abs(k.scale / r.scale - 2) < 0.2) {
        ++close;
        break;
      }
    }
  }
  EXPECT_GT(close, 0.7 * down.keypoints.size()) << close << " of " << down.keypoints.size();
  for (const Keypoint& k : down.keypoints) EXPECT_LE(k.x, 640);
}

TEST(ExtractSift, FlatImageHasNoFeatures) {
  GrayImage flat;
  flat.width = 200;
  flat.height = 100;
  flat.pixels.assign(200 * 100, 128);
  const SiftFeatures f = ExtractSift(flat, SiftOptions());
  EXPECT_TRUE(f.keypoints.empty());
  EXPECT_EQ(f.descriptors.rows(), 0);
}

TEST(ExtractSift, AdaptiveThresholdDeliversRequestedCountOnLowContrastImage) {
  // A low-contrast copy of a texture (grey levels squeezed to a tenth around 128).
  GrayImage image = testing::MakeTexturedImage(400, 300, 21);
  for (uint8_t& p : image.pixels) p = static_cast<uint8_t>(std::lround(128 + 0.1 * (p - 128.0)));
  SiftOptions fixed;
  fixed.max_num_features = 600;
  fixed.contrast_threshold = fixed.min_contrast_threshold = 0.04;  // no adaptation
  const SiftFeatures strict = ExtractSift(image, fixed);
  ASSERT_LT(NumLocations(strict), 600u);
  SiftOptions adaptive = fixed;
  adaptive.min_contrast_threshold = 0.005;
  const SiftFeatures got = ExtractSift(image, adaptive);
  EXPECT_EQ(NumLocations(got), 600u);
  EXPECT_EQ(static_cast<size_t>(got.descriptors.rows()), got.keypoints.size());
  // Stored order stays by scale, largest first.
  for (size_t i = 1; i < got.keypoints.size(); ++i) EXPECT_GE(got.keypoints[i - 1].scale, got.keypoints[i].scale);
  // Every keypoint of the strict detection is kept (strong ones come first).
  size_t kept = 0;
  for (const Keypoint& k : strict.keypoints)
    for (const Keypoint& g : got.keypoints)
      if (std::abs(k.x - g.x) < 0.01f && std::abs(k.y - g.y) < 0.01f && std::abs(k.scale - g.scale) < 0.01f) {
        ++kept;
        break;
      }
  EXPECT_GE(kept, 0.95 * strict.keypoints.size());
}

// Dark Gaussian blobs (sigma 3 px) on a grey background at known sub-pixel centres: SIFT's
// keypoint of each blob is at its centre. Without the correction of OpenCV's upscaling shift
// every keypoint was 0.25 px right of and below it.
TEST(ExtractSift, BlobKeypointsAtTheirCentres) {
  const int w = 400, h = 300;
  std::vector<Eigen::Vector2d> centres;
  for (int gy = 0; gy < 4; ++gy)
    for (int gx = 0; gx < 5; ++gx) centres.emplace_back(40 + 80 * gx + 0.13 * gx + 0.31, 40 + 70 * gy + 0.17 * gy + 0.6);
  GrayImage image;
  image.width = w;
  image.height = h;
  image.pixels.resize(static_cast<size_t>(w) * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      double v = 200;
      for (const Eigen::Vector2d& c : centres) v -= 150 * std::exp(-((x - c.x()) * (x - c.x()) + (y - c.y()) * (y - c.y())) / 18.0);
      image.pixels[static_cast<size_t>(y) * w + x] = static_cast<uint8_t>(std::lround(std::clamp(v, 0.0, 255.0)));
    }
  SiftOptions options;
  options.max_num_features = 1000;
  const SiftFeatures f = ExtractSift(image, options);
  Eigen::Vector2d mean_offset = Eigen::Vector2d::Zero();
  int found = 0;
  for (const Eigen::Vector2d& c : centres) {
    // The keypoint of the blob: nearest to its centre with a scale near the blob's (3 px).
    double best = 2.0;
    Eigen::Vector2d offset;
    for (const Keypoint& k : f.keypoints) {
      const Eigen::Vector2d d(k.x - c.x(), k.y - c.y());
      if (d.norm() < best && k.scale > 1.5 && k.scale < 6) {
        best = d.norm();
        offset = d;
      }
    }
    if (best < 2.0) {
      ++found;
      mean_offset += offset;
      EXPECT_LT(offset.norm(), 0.1) << c.transpose() << ": " << offset.transpose();
    }
  }
  ASSERT_EQ(found, static_cast<int>(centres.size()));
  mean_offset /= found;
  std::cout << "mean keypoint offset from the blob centres: " << mean_offset.transpose() << " px\n";
  EXPECT_LT(mean_offset.cwiseAbs().maxCoeff(), 0.03);
}

TEST(SiftOptions, CheckNamesField) {
  SiftOptions options;
  options.max_num_features = 0;
  try {
    options.Check();
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("max_num_features"), std::string::npos);
  }
}

}  // namespace
}  // namespace psfm
