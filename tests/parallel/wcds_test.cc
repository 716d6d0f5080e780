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
  // Measured: 0.290 at R_vw = 0 and 0.086 at R_vw = 1 (a 3.4x drop; the paper's literal step 3,
  // where every gray vertex is a candidate: 0.743 -> 0.086). Asserted: the drop at least 3.4 / 1.5,
  // the end points no further than 3x (resp. 1/1.5 toward 1) off.
  EXPECT_GT(ratios[0], 2.25 * ratios[10]);
  EXPECT_LT(ratios[10], 3 * 0.086);
  EXPECT_GT(ratios[0], 0.290 / 1.5);
  EXPECT_GT(ratios[0], ratios[5]);
  EXPECT_GE(ratios[5], ratios[10]);
  for (int k = 1; k <= 10; ++k) EXPECT_LE(ratios[k], ratios[k - 1] + 0.03) << "R_vw " << 0.1 * k;
  for (double r : ratios) EXPECT_LE(r, 0.40);  // literal step 3 at R_vw = 0: 0.743
}

// Real match graphs: edge weights high and nearly equal (0.9 +- 0.01 on a UAV grid whose images
// overlap the images within 2 or 3 grid steps). The set must stay connected, dominating,
// at most 35% of the images, and for R_vw >= 0.5 within 2.5x a plain greedy dominating set.
TEST(ExtractWcds, StaysSmallWhenEdgeWeightsAreHighAndNearlyEqual) {
  for (int reach : {2, 3}) {
    for (uint64_t seed : {1, 2, 3}) {
      const MatchGraph g = UavGrid(seed, 20, 15, reach, 0.9, 0.0, 0.01);
      const size_t greedy = GreedyDominatingSet(g).size();
      for (double r : {0.0, 0.5, 1.0}) {
        SCOPED_TRACE("reach " + std::to_string(reach) + " seed " + std::to_string(seed) + " R_vw " + std::to_string(r));
        const WcdsResult w = RunWcds(g, r);
        ASSERT_EQ(w.components.size(), 1u);
        EXPECT_TRUE(IsConnectedDominatingSet(g, w.components[0].vertices, w.components[0].black));
        EXPECT_LE(w.selected_ratio, 0.35);
        if (r >= 0.5) {
          EXPECT_LE(w.vertices.size(), 2.5 * greedy);
        }
        if (seed == 1) {
          std::printf("reach %d R_vw %.1f: WCDS %zu = %.3f, greedy dominating set %zu\n", reach, r, w.vertices.size(),
                      w.selected_ratio, greedy);
        }
      }
    }
  }
}

// Where the paper's literal step 3 (every gray vertex a candidate) breaks down, as on a real
// 167-image survey: the degrees vary (a hub image sees 120 others, so N_max_ngb is large and
// one white neighbour is worth little in Eq. 6) and the edge weights (0.9 +- 0.05) vary more
// than that: Eq. 5's edge term then keeps scanning gray vertices that dominate nothing new.
TEST(ExtractWcds, LiteralStepThreeGrowsTheSetOnRealLikeGraphs) {
  for (uint64_t seed : {1, 2, 3}) {
    MatchGraph grid = UavGrid(seed, 20, 15, 2, 0.9, 0.0, 0.05);
    EdgeList edges;
    for (const MatchGraphEdge& e : grid.edges) edges.push_back({{e.v1, e.v2}, e.weight});
    const int hub = 7 * 20 + 10;  // centre of the grid
    for (int v = 0; v < 300; ++v) {
      const int dx = std::abs(v % 20 - hub % 20), dy = std::abs(v / 20 - hub / 20);
      if (v != hub && (dx > 2 || dy > 2) && dx <= 6 && dy <= 6) edges.push_back({{std::min(v, hub), std::max(v, hub)}, 0.86});
    }
    const MatchGraph g = MakeGraphFromEdges(300, edges);
    const WcdsResult w = RunWcds(g, 0.5);
    WcdsOptions literal;
    literal.only_extending_vertices = false;
    const WcdsResult old = ExtractWcds(g, literal);
    const size_t greedy = GreedyDominatingSet(g).size();
    std::printf("seed %d: N_max %d, WCDS %.3f (%zu), literal step 3 %.3f (%zu), greedy dominating set %zu\n",
                static_cast<int>(seed), w.max_white_neighbors, w.selected_ratio, w.vertices.size(), old.selected_ratio,
                old.vertices.size(), greedy);
    EXPECT_TRUE(IsConnectedDominatingSet(g, w.components[0].vertices, w.components[0].black));
    EXPECT_TRUE(IsConnectedDominatingSet(g, old.components[0].vertices, old.components[0].black));
    EXPECT_LE(w.selected_ratio, 0.35);
    EXPECT_LE(w.vertices.size(), 3 * greedy);
    EXPECT_GT(old.vertices.size(), 2 * w.vertices.size());
  }
}

TEST(WcdsOptions, RatioOutsideRangeThrows) {
  WcdsOptions o;
  o.vertex_weight_ratio = -0.1;
  EXPECT_THROW(o.Check(), InputError);
}

}  // namespace
}  // namespace psfm
