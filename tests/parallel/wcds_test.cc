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
  // Hub 0 -> {1 (w 0.2), 2 (w 0.9), 3 (w 0.3)}; 1 -> {4, 6}, 2 -> 5 (w 0.1). Start 0 (3 white
  // neighbours, tie with 1 -> lowest). MCDS scans 1 (2 white neighbours) before 2 (1); with
  // R_vw = 0 the strongest edge goes first: 2, then 1. 3 never has a white neighbour: never scanned.
  const MatchGraph g = MakeGraphFromEdges(
      7, {{{0, 1}, 0.2}, {{0, 2}, 0.9}, {{0, 3}, 0.3}, {{1, 4}, 0.1}, {{1, 6}, 0.1}, {{2, 5}, 0.1}});
  EXPECT_EQ(RunWcds(g, 1.0).components[0].black, (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(RunWcds(g, 0.0).components[0].black, (std::vector<int>{0, 2, 1}));
  // R_vw = 0.5, N_max_ngb = 3: 1 -> 0.5*2/3 + 0.5*0.2 = 0.433 < 2 -> 0.5*1/3 + 0.5*0.9 = 0.617.
  EXPECT_EQ(RunWcds(g, 0.5).components[0].black, (std::vector<int>{0, 2, 1}));
}

TEST(ExtractWcds, GrayVerticesWithoutWhiteNeighboursAreNotScanned) {
  // Hub 0 -> {1 (w 0.2), 2 (w 0.9), 3 (w 0.3)}; 1 -> 4. Only 1 extends the domination. The
  // paper's literal step 3 (every gray vertex a candidate) with R_vw = 0 scans 2 and 3 first.
  const MatchGraph g = MakeGraphFromEdges(5, {{{0, 1}, 0.2}, {{0, 2}, 0.9}, {{0, 3}, 0.3}, {{1, 4}, 0.1}});
  for (double r : {0.0, 0.5, 1.0}) EXPECT_EQ(RunWcds(g, r).components[0].black, (std::vector<int>{0, 1}));
  WcdsOptions literal;
  literal.vertex_weight_ratio = 0.0;
  literal.only_extending_vertices = false;
  EXPECT_EQ(ExtractWcds(g, literal).components[0].black, (std::vector<int>{0, 2, 3, 1}));
}

TEST(GreedyDominatingSet, HandMadeGraphs) {
  // Star: its centre. Chain of 5: 1 (dominates 0, 1, 2), then 3 (dominates 3, 4; tie with 4 -> 3).
  EXPECT_EQ(GreedyDominatingSet(MakeGraphFromEdges(4, {{{2, 0}, 1}, {{2, 1}, 1}, {{2, 3}, 1}})), std::vector<int>{2});
  EXPECT_EQ(GreedyDominatingSet(MakeGraphFromEdges(5, {{{0, 1}, 1}, {{1, 2}, 1}, {{2, 3}, 1}, {{3, 4}, 1}})),
            (std::vector<int>{1, 3}));
  // Two components and an isolated vertex: every one needs a vertex.
  EXPECT_EQ(GreedyDominatingSet(MakeGraphFromEdges(5, {{{0, 1}, 1}, {{2, 3}, 1}})), (std::vector<int>{0, 2, 4}));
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

// A UAV-like block: a cols x rows grid of images, each overlapping the images within `reach`
// grid steps. Edge weight: base - slope * distance + uniform noise in [-noise, noise].
MatchGraph UavGrid(uint64_t seed, int cols = 20, int rows = 15, int reach = 2, double base = 1.0, double slope = 0.3,
                   double noise = 0.05) {
  Rng rng = MakeRng(seed);
  std::uniform_real_distribution<double> u(-noise, noise);
  EdgeList edges;
  for (int a = 0; a < cols * rows; ++a) {
    for (int b = a + 1; b < cols * rows; ++b) {
      const int dx = std::abs(a % cols - b % cols), dy = std::abs(a / cols - b / cols);
      if (dx > reach || dy > reach) continue;
      const double d = std::hypot(dx, dy);
      edges.push_back({{a, b}, std::clamp(base - slope * d + u(rng), 0.01, 1.0)});
    }
  }
  return MakeGraphFromEdges(cols * rows, edges);
}

TEST(ExtractWcds, SelectedRatioFallsAsVertexWeightRatioRises) {
  // Edge weights 1 - 0.3 d +- 0.05: a strong edge means a near neighbour, so R_vw -> 0 picks
  // near (little-extending) neighbours and the set grows, as in the paper's Fig. 8a.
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
  EXPECT_GT(ratios[0], 1.5 * ratios[10]);
  EXPECT_GT(ratios[0], ratios[5]);
  EXPECT_GE(ratios[5], ratios[10]);
  for (int k = 1; k <= 10; ++k) EXPECT_LE(ratios[k], ratios[k - 1] + 0.03) << "R_vw " << 0.1 * k;
  for (double r : ratios) EXPECT_LE(r, 0.40);  // literal step 3 at R_vw = 0: 0.743
}

// Real match graphs: weights high and nearly equal (0.9 +- 0.01, and +- 0.05 with a wider
// reach). The set must stay connected, dominating, within the paper's 10-35% and within a
// small factor of a plain greedy dominating set; the literal step 3 takes most of the graph.
TEST(ExtractWcds, StaysSmallWhenEdgeWeightsAreHighAndNearlyEqual) {
  struct Case {
    int reach;
    double noise;
  };
  for (const Case& c : {Case{2, 0.01}, Case{3, 0.01}, Case{3, 0.05}}) {
    for (uint64_t seed : {1, 2, 3}) {
      const MatchGraph g = UavGrid(seed, 20, 15, c.reach, 0.9, 0.0, c.noise);
      const size_t greedy = GreedyDominatingSet(g).size();
      for (double r : {0.0, 0.5, 1.0}) {
        SCOPED_TRACE("reach " + std::to_string(c.reach) + " noise " + std::to_string(c.noise) + " seed " +
                     std::to_string(seed) + " R_vw " + std::to_string(r));
        const WcdsResult w = RunWcds(g, r);
        ASSERT_EQ(w.components.size(), 1u);
        EXPECT_TRUE(IsConnectedDominatingSet(g, w.components[0].vertices, w.components[0].black));
        EXPECT_GE(w.selected_ratio, 0.02);
        EXPECT_LE(w.selected_ratio, 0.35);
        EXPECT_LE(w.vertices.size(), 3 * greedy);
        WcdsOptions literal;
        literal.vertex_weight_ratio = r;
        literal.only_extending_vertices = false;
        const WcdsResult old = ExtractWcds(g, literal);
        EXPECT_TRUE(IsConnectedDominatingSet(g, old.components[0].vertices, old.components[0].black));
        EXPECT_LE(w.vertices.size(), old.vertices.size());
        if (seed == 1)
          std::printf("reach %d noise %.2f R_vw %.1f: ratio %.3f (literal step 3 %.3f), greedy DS %zu, WCDS %zu\n",
                      c.reach, c.noise, r, w.selected_ratio, old.selected_ratio, greedy, w.vertices.size());
      }
    }
  }
}

TEST(WcdsOptions, RatioOutsideRangeThrows) {
  WcdsOptions o;
  o.vertex_weight_ratio = -0.1;
  EXPECT_THROW(o.Check(), InputError);
}

}  // namespace
}  // namespace psfm
