#include "retrieval/kmeans.h"

#include <gtest/gtest.h>

#include <numeric>
#include <random>

namespace psfm {
namespace {

// Three well separated blobs: k-means with k = 3 recovers them exactly.
TEST(KMeans, SeparatedBlobsRecovered) {
  std::mt19937 rng(3);
  std::normal_distribution<float> noise(0.f, 1.f);
  FloatDescriptors data(300, 128);
  for (int i = 0; i < 300; ++i) {
    for (int k = 0; k < 128; ++k) data(i, k) = noise(rng) + (k == i % 3 ? 100.f : 0.f);
  }
  std::vector<uint32_t> idx(300);
  std::iota(idx.begin(), idx.end(), 0u);
  KMeansOptions o;
  o.num_clusters = 3;
  const KMeansResult r = KMeans(data, idx, o);
  ASSERT_EQ(r.centroids.rows(), 3);
  for (int i = 3; i < 300; ++i) EXPECT_EQ(r.assignment[i], r.assignment[i % 3]);
  EXPECT_NE(r.assignment[0], r.assignment[1]);
  EXPECT_NE(r.assignment[1], r.assignment[2]);
  EXPECT_NE(r.assignment[0], r.assignment[2]);
  for (int s : r.sizes) EXPECT_EQ(s, 100);
}

TEST(KMeans, DeterministicAcrossThreadCounts) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(0.f, 50.f);
  FloatDescriptors data(5000, 128);
  for (int i = 0; i < data.rows(); ++i) {
    for (int k = 0; k < 128; ++k) data(i, k) = u(rng);
  }
  std::vector<uint32_t> idx(5000);
  std::iota(idx.begin(), idx.end(), 0u);
  KMeansOptions o;
  o.num_clusters = 8;
  o.num_threads = 1;
  const KMeansResult a = KMeans(data, idx, o);
  o.num_threads = 3;
  const KMeansResult b = KMeans(data, idx, o);
  EXPECT_EQ(a.assignment, b.assignment);
  EXPECT_TRUE(a.centroids == b.centroids);
}

TEST(KMeans, FewerDistinctPointsThanClusters) {
  FloatDescriptors data = FloatDescriptors::Zero(10, 128);
  data.row(5).setConstant(1.f);
  std::vector<uint32_t> idx(10);
  std::iota(idx.begin(), idx.end(), 0u);
  KMeansOptions o;
  o.num_clusters = 5;
  const KMeansResult r = KMeans(data, idx, o);
  EXPECT_EQ(r.centroids.rows(), 2);
  EXPECT_NE(r.assignment[5], r.assignment[0]);
}

}  // namespace
}  // namespace psfm
