#include "parallel/normalized_cut.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/check.h"
#include "core/random.h"

namespace psfm {
namespace {

using EdgeList = std::vector<std::pair<std::pair<int, int>, double>>;

// `blocks` communities of `size` vertices: dense strong edges inside, sparse weak ones between,
// plus a weak ring between consecutive blocks so the graph is connected.
MatchGraph PlantedGraph(int blocks, int size, uint64_t seed) {
  Rng rng = MakeRng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  EdgeList edges;
  const int n = blocks * size;
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      const bool same = i / size == j / size;
      if (same && u(rng) < 0.5) edges.push_back({{i, j}, 0.6 + 0.4 * u(rng)});
      if (!same && u(rng) < 0.02) edges.push_back({{i, j}, 0.05});
    }
  }
  for (int b = 0; b + 1 < blocks; ++b) edges.push_back({{b * size, (b + 1) * size}, 0.05});
  return MakeGraphFromEdges(n, edges);
}

void ExpectPartition(const MatchGraph& g, const ClusteringResult& r, int cluster_size) {
  std::vector<int> count(g.NumVertices(), 0);
  for (size_t c = 0; c < r.clusters.size(); ++c) {
    EXPECT_LE(r.clusters[c].size(), static_cast<size_t>(cluster_size));
    EXPECT_FALSE(r.clusters[c].empty());
    EXPECT_EQ(ConnectedComponents(g, r.clusters[c]).size(), 1u) << "cluster " << c << " not connected";
    for (int v : r.clusters[c]) {
      ++count[v];
      EXPECT_EQ(r.cluster_of_vertex[v], static_cast<int>(c));
    }
  }
  for (size_t v = 0; v < count.size(); ++v) EXPECT_EQ(count[v], 1) << "vertex " << v;
}

TEST(NormalizedCutClustering, FindsPlantedCommunities) {
  for (uint64_t seed : {1, 2, 3}) {
    const MatchGraph g = PlantedGraph(4, 30, seed);
    NormalizedCutOptions o;
    o.cluster_size = 40;
    const ClusteringResult r = NormalizedCutClustering(g, o);
    ExpectPartition(g, r, 40);
    ASSERT_EQ(r.clusters.size(), 4u) << "seed " << seed;
    for (int b = 0; b < 4; ++b) {
      std::vector<int> block(30);
      for (int k = 0; k < 30; ++k) block[k] = b * 30 + k;
      EXPECT_EQ(r.clusters[b], block) << "seed " << seed;
    }
    EXPECT_EQ(r.num_bisections, 3);
    EXPECT_EQ(r.num_eigen_fallbacks, 0);
  }
}

TEST(NormalizedCutClustering, SmallGraphUsesDenseSolverAndFindsBlocks) {
  const MatchGraph g = PlantedGraph(2, 8, 5);  // 16 vertices < dense_max_vertices
  NormalizedCutOptions o;
  o.cluster_size = 10;
  const ClusteringResult r = NormalizedCutClustering(g, o);
  ASSERT_EQ(r.clusters.size(), 2u);
  EXPECT_EQ(r.clusters[0], (std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7}));
}

TEST(NormalizedCutClustering, SizesRespectTheLimitOnAUavGrid) {
  // 20 x 15 grid, each image linked to the images within two steps.
  const int cols = 20, rows = 15;
  EdgeList edges;
  for (int a = 0; a < cols * rows; ++a) {
    for (int b = a + 1; b < cols * rows; ++b) {
      const int dx = std::abs(a % cols - b % cols), dy = std::abs(a / cols - b / cols);
      if (dx <= 2 && dy <= 2) edges.push_back({{a, b}, 1.0 - 0.3 * std::hypot(dx, dy)});
    }
  }
  const MatchGraph g = MakeGraphFromEdges(cols * rows, edges);
  for (int size : {100, 37, 10}) {
    NormalizedCutOptions o;
    o.cluster_size = size;
    const ClusteringResult r = NormalizedCutClustering(g, o);
    ExpectPartition(g, r, size);
    EXPECT_GE(r.clusters.size(), static_cast<size_t>((cols * rows + size - 1) / size));
    EXPECT_LE(r.clusters.size(), static_cast<size_t>(4 * cols * rows / size + 1)) << "size " << size;
    // Deterministic.
    EXPECT_EQ(NormalizedCutClustering(g, o).clusters, r.clusters);
  }
}

TEST(NormalizedCutClustering, DisconnectedInputSplitIntoComponents) {
  EdgeList edges;
  for (int i = 0; i < 10; ++i) edges.push_back({{i, (i + 1) % 10}, 1.0});       // ring 0..9
  for (int i = 10; i < 24; ++i) edges.push_back({{i, i + 1}, 1.0});             // chain 10..24
  const MatchGraph g = MakeGraphFromEdges(26, edges);                           // 25 isolated
  NormalizedCutOptions o;
  const ClusteringResult r = NormalizedCutClustering(g, o);
  ASSERT_EQ(r.clusters.size(), 3u);
  EXPECT_EQ(r.clusters[0].size(), 10u);
  EXPECT_EQ(r.clusters[1].size(), 15u);
  EXPECT_EQ(r.clusters[2], std::vector<int>{25});
  EXPECT_EQ(r.num_bisections, 0);
  ExpectPartition(g, r, 100);
}

TEST(NormalizedCutClustering, ChainSplitAtTheWeakLink) {
  EdgeList edges;
  for (int i = 0; i + 1 < 30; ++i) edges.push_back({{i, i + 1}, i == 11 ? 0.01 : 1.0});
  const MatchGraph g = MakeGraphFromEdges(30, edges);
  NormalizedCutOptions o;
  o.cluster_size = 20;
  const ClusteringResult r = NormalizedCutClustering(g, o);
  ASSERT_EQ(r.clusters.size(), 2u);
  EXPECT_EQ(r.clusters[0].size(), 12u);
  EXPECT_EQ(r.clusters[1].size(), 18u);
}

TEST(NormalizedCutValue, HandComputed) {
  const MatchGraph g = MakeGraphFromEdges(4, {{{0, 1}, 1}, {{1, 2}, 0.1}, {{2, 3}, 1}, {{3, 0}, 0.1}});
  const std::vector<int> all = {0, 1, 2, 3};
  // cut = 0.2, assoc(A) = assoc(B) = 2.2
  EXPECT_DOUBLE_EQ(NormalizedCutValue(g, all, {1, 1, 0, 0}), 2 * 0.2 / 2.2);
  // A = {0, 2}: cut = 2.2 (everything), assoc = 2.2 each -> 2
  EXPECT_DOUBLE_EQ(NormalizedCutValue(g, all, {1, 0, 1, 0}), 2.0);
}

TEST(NormalizedCutOptions, BadValuesThrow) {
  NormalizedCutOptions o;
  o.cluster_size = 0;
  EXPECT_THROW(o.Check(), InputError);
  o = {};
  o.min_cluster_fraction = 2;
  EXPECT_THROW(o.Check(), InputError);
}

}  // namespace
}  // namespace psfm
