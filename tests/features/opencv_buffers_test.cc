#include "features/opencv_buffers.h"

#include <gtest/gtest.h>

#include <iostream>

#include <opencv2/core.hpp>

#include "features/sift.h"
#include "testing/features_images.h"

namespace psfm {
namespace {

bool SameFeatures(const SiftFeatures& a, const SiftFeatures& b) {
  if (a.keypoints.size() != b.keypoints.size() || a.descriptors != b.descriptors) return false;
  for (size_t i = 0; i < a.keypoints.size(); ++i) {
    const Keypoint &p = a.keypoints[i], &q = b.keypoints[i];
    if (p.x != q.x || p.y != q.y || p.scale != q.scale || p.orientation != q.orientation) return false;
  }
  return true;
}

// The cache changes where OpenCV's pyramids live, not their values; the second image of a size
// reuses the first one's blocks, and the scope's end frees them and restores the allocator.
TEST(ScopedBufferCache, SameFeaturesAndReusedBlocks) {
  const GrayImage image1 = testing::MakeTexturedImage(800, 600, 1), image2 = testing::MakeTexturedImage(800, 600, 2);
  SiftOptions options;
  options.max_num_features = 2000;
  const SiftFeatures plain1 = ExtractSift(image1, options), plain2 = ExtractSift(image2, options);
  cv::MatAllocator* const before = cv::Mat::getDefaultAllocator();
  const BufferCacheStats start = GetBufferCacheStats();
  {
    const ScopedBufferCache cache(size_t{1} << 30);
    EXPECT_NE(cv::Mat::getDefaultAllocator(), before);
    EXPECT_TRUE(SameFeatures(ExtractSift(image1, options), plain1));
    const BufferCacheStats first = GetBufferCacheStats();
    EXPECT_GT(first.misses, start.misses);
    EXPECT_GT(first.cached_bytes, size_t{1} << 20);  // the pyramid's blocks, kept
    EXPECT_TRUE(SameFeatures(ExtractSift(image2, options), plain2));
    const BufferCacheStats second = GetBufferCacheStats();
    // Nearly every large block of the second image came from the cache.
    std::cout << "first image: " << first.misses - start.misses << " large blocks allocated; second: "
              << second.hits - first.hits << " reused, " << second.misses - first.misses << " allocated\n";
    EXPECT_GT(second.hits - first.hits, 10 * (second.misses - first.misses));
    {
      const ScopedBufferCache nested(size_t{1} << 30);  // nested scopes share the one cache
    }
    EXPECT_GT(GetBufferCacheStats().cached_bytes, 0u);
  }
  EXPECT_EQ(cv::Mat::getDefaultAllocator(), before);
  EXPECT_EQ(GetBufferCacheStats().cached_bytes, 0u);
  // Outside any scope, blocks are neither taken nor kept.
  const BufferCacheStats after = GetBufferCacheStats();
  EXPECT_TRUE(SameFeatures(ExtractSift(image1, options), plain1));
  EXPECT_EQ(GetBufferCacheStats().hits, after.hits);
  EXPECT_EQ(GetBufferCacheStats().cached_bytes, 0u);
}

// A full cache frees what it cannot keep; a small limit still gives the same features.
TEST(ScopedBufferCache, LimitIsRespected) {
  const GrayImage image = testing::MakeTexturedImage(800, 600, 3);
  SiftOptions options;
  options.max_num_features = 1000;
  const SiftFeatures plain = ExtractSift(image, options);
  const ScopedBufferCache cache(size_t{4} << 20);
  for (int k = 0; k < 2; ++k) {
    EXPECT_TRUE(SameFeatures(ExtractSift(image, options), plain));
    EXPECT_LE(GetBufferCacheStats().cached_bytes, size_t{4} << 20);
  }
}

// A Mat allocated inside the scope may outlive it.
TEST(ScopedBufferCache, MatOutlivingTheScopeIsFreed) {
  cv::Mat kept;
  {
    const ScopedBufferCache cache(size_t{64} << 20);
    kept = cv::Mat(2048, 2048, CV_32F, cv::Scalar(1.5f));
  }
  EXPECT_EQ(kept.at<float>(2047, 2047), 1.5f);
  kept.release();
  EXPECT_EQ(GetBufferCacheStats().cached_bytes, 0u);
}

}  // namespace
}  // namespace psfm
