#include "scene/correspondence_graph.h"

#include <gtest/gtest.h>

#include "core/check.h"

namespace psfm {
namespace {

MapperInput Input() {
  MapperInput input;
  input.cameras[1] = Camera::Pinhole(1, 100, 100, 100, 100, 50, 50);
  for (image_t id : {2, 5, 9}) input.images[id] = MapperImage{id, 1, "", std::vector<Eigen::Vector2d>(5)};
  input.pairs = {{2, 5, {{0, 1}, {1, 2}, {0, 1}}}, {2, 9, {{0, 4}}}, {5, 9, {{1, 4}, {3, 3}, {4, 0}}}};
  return input;
}

TEST(CorrespondenceGraph, FindsCorrespondencesOfAFeature) {
  const CorrespondenceGraph g(Input());
  auto r = g.FindCorrespondences(2, 0);
  ASSERT_EQ(r.size(), 2u);
  EXPECT_EQ(r.begin()[0], (TrackElement{5, 1}));
  EXPECT_EQ(r.begin()[1], (TrackElement{9, 4}));
  EXPECT_EQ(g.NumCorrespondences(5, 1), 2u);  // 2:0 and 9:4
  EXPECT_EQ(g.NumCorrespondences(2, 3), 0u);
  EXPECT_EQ(g.NumObservations(2), 2u);
  EXPECT_EQ(g.NumObservations(9), 3u);
}

TEST(CorrespondenceGraph, CountsPairsWithoutDuplicates) {
  const CorrespondenceGraph g(Input());
  EXPECT_EQ(g.NumCorrespondencesBetween(2, 5), 2);  // duplicate (0, 1) kept once
  EXPECT_EQ(g.NumCorrespondencesBetween(5, 2), 2);
  EXPECT_EQ(g.NumCorrespondencesBetween(5, 9), 3);
  EXPECT_EQ(g.Neighbors(5), (std::vector<std::pair<image_t, int>>{{2, 2}, {9, 3}}));
  EXPECT_EQ(g.FindMatchesBetween(9, 5), (std::vector<FeatureMatch>{{0, 4}, {3, 3}, {4, 1}}));
}

TEST(CorrespondenceGraph, MinNumMatchesDropsWeakPairs) {
  const CorrespondenceGraph g(Input(), 2);
  EXPECT_EQ(g.NumCorrespondencesBetween(2, 9), 0);
  EXPECT_EQ(g.NumCorrespondences(2, 0), 1u);
  EXPECT_EQ(g.Neighbors(9).size(), 1u);
}

TEST(CorrespondenceGraph, DenseIndices) {
  const CorrespondenceGraph g(Input());
  EXPECT_EQ(g.ImageIds(), (std::vector<image_t>{2, 5, 9}));
  EXPECT_EQ(g.ImageIndex(9), 2u);
  EXPECT_EQ(g.FeatureIndex(5, 3), 8u);
  EXPECT_EQ(g.NumFeatures(), 15u);
  EXPECT_FALSE(g.HasImage(3));
  EXPECT_THROW(g.ImageIndex(3), CheckError);
}

TEST(CorrespondenceGraph, BadInputThrows) {
  MapperInput input = Input();
  input.pairs.push_back({2, 5, {{7, 0}}});
  EXPECT_THROW(CorrespondenceGraph{input}, InputError);
  input = Input();
  input.pairs.push_back({2, 4, {{0, 0}}});
  EXPECT_THROW(CorrespondenceGraph{input}, InputError);
}

}  // namespace
}  // namespace psfm
