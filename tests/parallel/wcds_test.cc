#include "parallel/wcds.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/check.h"
#include "core/random.h"

namespace psfm {
namespace {

using EdgeList = std::vector<std::pair<std::pair<int, int>, double>>;

WcdsResult RunWcds(const MatchGraph& g, double r_vw) {
  WcdsOptions o;
  o.vertex_weight_ratio = r_vw;
  return ExtractWcds(g, o);
}

TEST(ExtractWcds, StarIsItsCentre) {
  const MatchGraph g = MakeGraphFromEdges(6, {{{3, 0}, 1}, {{3, 1}, 1}, {{3, 2}, 1}, {{3, 4}, 1}, {{3, 5}, 1}});
  for (double r : {0.0, 0.5, 1.0}) {
    const WcdsResult w = RunWcds(g, r);
    EXPECT_EQ(w.vertices, std::vector<int>{3});
    EXPECT_EQ(w.image_ids, std::vector<image_t>{4});
    EXPECT_EQ(w.max_white_neighbors, 5);
    EXPECT_DOUBLE_EQ(w.selected_ratio, 1.0 / 6.0);
  }
}

TEST(ExtractWcds, ChainTakesTheInnerVertices) {
  const MatchGraph g = MakeGraphFromEdges(5, {{{0, 1}, 1}, {{1, 2}, 1}, {{2, 3}, 1}, {{3, 4}, 1}});
  const WcdsResult w = RunWcds(g, 0.5);
  // Start: most white neighbours, tie 1/2/3 -> 1; then 2 (one white neighbour) beats 0 (none).
  ASSERT_EQ(w.components.size(), 1u);
  EXPECT_EQ(w.components[0].black, (std::vector<int>{1, 2, 3}));
}

TEST(ExtractWcds, TiesGoToTheLowestVertex) {
  // 4-cycle with equal weights: start 0; gray 1 and 3 tie -> 1.
  const MatchGraph g = MakeGraphFromEdges(4, {{{0, 1}, 1}, {{1, 2}, 1}, {{2, 3}, 1}, {{3, 0}, 1}});
  EXPECT_EQ(RunWcds(g, 0.5).components[0].black, (std::vector<int>{0, 1}));
  EXPECT_EQ(RunWcds(g, 1.0).components[0].black, (std::vector<int>{0, 1}));
}

TEST(ExtractWcds, TwoComponentsHandledSeparately) {
  const MatchGraph g = MakeGraphFromEdges(8, {{{0, 1}, 1}, {{0, 2}, 1}, {{0, 3}, 1}, {{4, 5}, 1}, {{5, 6}, 1}});
  const WcdsResult w = RunWcds(g, 0.5);
  EXPECT_EQ(w.vertices, (std::vector<int>{0, 5, 7}));  // vertex 7 is isolated: its own set
  ASSERT_EQ(w.components.size(), 3u);
  EXPECT_EQ(w.components[0].vertices, (std::vector<int>{0, 1, 2, 3}));
  EXPECT_EQ(w.components[1].black, std::vector<int>{5});
  EXPECT_EQ(w.components[2].black, std::vector<int>{7});
  for (const WcdsComponent& c : w.components) EXPECT_TRUE(IsConnectedDominatingSet(g, c.vertices, c.black));
}

TEST(ExtractWcds, EdgeWeightSteersTheSelection) {
  // Hub 0 -> {1 (w 0.2), 2 (w 0.9), 3 (w 0.3)}; 1 -> 4. MCDS takes {0, 1}; with R_vw = 0 the
  // strongest gray vertex is scanned first even without white neighbours: 0, 2, 3, 1.
  const MatchGraph g = MakeGraphFromEdges(5, {{{0, 1}, 0.2}, {{0, 2}, 0.9}, {{0, 3}, 0.3}, {{1, 4}, 0.1}});
  EXPECT_EQ(RunWcds(g, 1.0).components[0].black, (std::vector<int>{0, 1}));
  EXPECT_EQ(RunWcds(g, 0.0).components[0].black, (std::vector<int>{0, 2, 3, 1}));
  // R_vw = 0.5: 1 -> 0.5*1/3 + 0.5*0.2 = 0.267 < 2 -> 0.45: 2 first, then 1 (0.267 > 0.15).
  EXPECT_EQ(RunWcds(g, 0.5).components[0].black, (std::vector<int>{0, 2, 1}));
}

MatchGraph RandomGraph(int n, double p, uint64_t seed) {
  Rng rng = MakeRng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  EdgeList edges;
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      if (u(rng) < p) edges.push_back({{i, j}, u(rng)});
    }
  }
  return MakeGraphFromEdges(n, edges);
}

TEST(ExtractWcds, ConnectedAndDominatingOnRandomGraphs) {
  for (uint64_t seed = 0; seed < 30; ++seed) {
    const MatchGraph g = RandomGraph(60, 0.02 + 0.004 * seed, seed);
    for (double r : {0.0, 0.3, 0.5, 1.0}) {
      const WcdsResult w = RunWcds(g, r);
      size_t total = 0;
      for (const WcdsComponent& c : w.components) {
        EXPECT_TRUE(IsConnectedDominatingSet(g, c.vertices, c.black)) << "seed " << seed << " r " << r;
        total += c.black.size();
      }
      EXPECT_EQ(total, w.vertices.size());
    }
  }
}

TEST(IsConnectedDominatingSet, DetectsViolations) {
  const MatchGraph g = MakeGraphFromEdges(5, {{{0, 1}, 1}, {{1, 2}, 1}, {{2, 3}, 1}, {{3, 4}, 1}});
  const std::vector<int> all = {0, 1, 2, 3, 4};
  EXPECT_TRUE(IsConnectedDominatingSet(g, all, {1, 2, 3}));
  EXPECT_FALSE(IsConnectedDominatingSet(g, all, {1, 3}));     // not connected
  EXPECT_FALSE(IsConnectedDominatingSet(g, all, {1, 2}));     // 4 not dominated
  EXPECT_FALSE(IsConnectedDominatingSet(g, all, {}));
}

// A UAV-like block: a 20 x 15 grid of images, each overlapping the images within two grid
// steps; edge weights fall with the distance (more overlap, more inliers) plus noise.
MatchGraph UavGrid(uint64_t seed) {
  const int cols = 20, rows = 15;
  Rng rng = MakeRng(seed);
  std::uniform_real_distribution<double> noise(-0.05, 0.05);
  EdgeList edges;
  for (int a = 0; a < cols * rows; ++a) {
    for (int b = a + 1; b < cols * rows; ++b) {
      const int dx = std::abs(a % cols - b % cols), dy = std::abs(a / cols - b / cols);
      if (dx > 2 || dy > 2) continue;
      const double d = std::hypot(dx, dy);
      edges.push_back({{a, b}, std::clamp(1.0 - 0.3 * d + noise(rng), 0.01, 1.0)});
    }
  }
  return MakeGraphFromEdges(cols * rows, edges);
}

TEST(ExtractWcds, SelectedRatioFallsAsVertexWeightRatioRises) {
  const MatchGraph g = UavGrid(4);
  std::vector<double> ratios;
  for (int k = 0; k <= 10; ++k) {
    const WcdsResult w = RunWcds(g, 0.1 * k);
    ASSERT_TRUE(IsConnectedDominatingSet(g, w.components[0].vertices, w.components[0].black));
    ratios.push_back(w.selected_ratio);
  }
  std::string line;
  for (double r : ratios) line += std::to_string(r).substr(0, 5) + " ";
  std::printf("selected ratio for R_vw = 0.0 .. 1.0: %s\n", line.c_str());
  // Measured: 0.743 at R_vw = 0 and 0.086 at R_vw = 1 (an 8.6x drop); asserted within 3x: the
  // drop at least 8.6 / 3, the end points no further than 3x (resp. 1/1.5 toward 1) off.
  EXPECT_GT(ratios[0], 2.87 * ratios[10]);
  EXPECT_LT(ratios[10], 3 * 0.086);
  EXPECT_GT(ratios[0], 0.743 / 1.5);
  EXPECT_GT(ratios[0], ratios[5]);
  EXPECT_GT(ratios[5], ratios[10]);
  for (int k = 1; k <= 10; ++k) EXPECT_LE(ratios[k], ratios[k - 1] + 0.03) << "R_vw " << 0.1 * k;
}

TEST(WcdsOptions, RatioOutsideRangeThrows) {
  WcdsOptions o;
  o.vertex_weight_ratio = -0.1;
  EXPECT_THROW(o.Check(), InputError);
}

}  // namespace
}  // namespace psfm
