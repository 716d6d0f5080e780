#include "retrieval/inverted_index.h"

#include <gtest/gtest.h>

#include <cmath>

#include "testing/retrieval_synthetic.h"

namespace psfm {
namespace {

double DenseL1Distance(const BowVector& q, const BowVector& d, size_t num_words) {
  std::vector<double> a(num_words, 0.0), b(num_words, 0.0);
  for (const auto& [w, v] : q) a[w] = v;
  for (const auto& [w, v] : d) b[w] = v;
  double s = 0;
  for (size_t i = 0; i < num_words; ++i) s += std::abs(a[i] - b[i]);
  return s;
}

TEST(MakeBowVector, TfIdfL1Normalised) {
  const std::vector<double> idf = {1.0, 2.0, 0.0, 0.5};
  // tf: word0 x2, word1 x1, word2 x3 (idf 0: dropped), word3 x4 -> weights 2, 2, 0, 2 -> 1/3 each.
  const BowVector v = MakeBowVector({3, 0, 1, 2, 2, 0, 3, 2, 3, 3}, idf);
  ASSERT_EQ(v.size(), 3u);
  EXPECT_EQ(v[0].first, 0u);
  EXPECT_EQ(v[1].first, 1u);
  EXPECT_EQ(v[2].first, 3u);
  for (const auto& e : v) EXPECT_DOUBLE_EQ(e.second, 1.0 / 3.0);
  EXPECT_TRUE(MakeBowVector({2, 2}, idf).empty());
}

TEST(L1Score, HandMadeVectorsExact) {
  const BowVector q = {{0, 0.5}, {2, 0.25}, {5, 0.25}};
  const BowVector d = {{0, 0.25}, {3, 0.5}, {5, 0.25}};
  // shared words 0 and 5: (0.5 + 0.25 - 0.25) + (0.25 + 0.25 - 0) = 1.0
  EXPECT_DOUBLE_EQ(L1Score(q, d), 1.0);
  EXPECT_DOUBLE_EQ(L1Score(q, d), 2.0 - DenseL1Distance(q, d, 6));
  EXPECT_DOUBLE_EQ(L1Score(q, q), 2.0);
  EXPECT_DOUBLE_EQ(L1Score(q, {{1, 1.0}}), 0.0);
  EXPECT_DOUBLE_EQ(L1Score(q, {}), 0.0);
}

TEST(L1Score, SparseFormulaEqualsDenseOnRandomVectors) {
  Rng rng = MakeRng(3);
  std::uniform_int_distribution<word_t> word(0, 49);
  const std::vector<double> idf(50, 1.0);
  for (int trial = 0; trial < 50; ++trial) {
    std::vector<word_t> a(20), b(30);
    for (auto& w : a) w = word(rng);
    for (auto& w : b) w = word(rng);
    const BowVector q = MakeBowVector(a, idf), d = MakeBowVector(b, idf);
    EXPECT_NEAR(L1Score(q, d), 2.0 - DenseL1Distance(q, d, 50), 1e-12);
  }
}

// A tree over 4 well separated descriptors -> 4 words; images described directly by words.
VocabTree FourWordTree() {
  FloatDescriptors d(4, 128);
  for (int i = 0; i < 4; ++i) d.row(i) = testing::RandomRootSiftDescriptor(1, i).cast<float>();
  VocabTreeOptions o;
  o.branching = 4;
  o.depth = 1;
  return VocabTree::Train(d, o);
}

TEST(InvertedIndex, QueryRanksByScoreAndMatchesPairwiseScore) {
  const VocabTree tree = FourWordTree();
  ASSERT_EQ(tree.NumWords(), 4u);
  InvertedIndex index(tree);
  index.Add(10, {0, 1});
  index.Add(11, {0, 1});
  index.Add(12, {1, 2});
  index.Add(13, {3});
  index.Add(14, {2, 3});
  index.Finalize();
  const auto results = index.QueryIndexed(10, 10);
  ASSERT_EQ(results.size(), 2u);  // 13 and 14 share no word with 10
  EXPECT_EQ(results[0].image_id, 11u);
  EXPECT_DOUBLE_EQ(results[0].score, 2.0);
  EXPECT_EQ(results[1].image_id, 12u);
  EXPECT_NEAR(results[1].score, L1Score(index.Vector(10), index.Vector(12)), 1e-12);
  // idf from the 5 indexed images: word 0 in 2 -> ln 2.5; word 1 in 3 -> ln(5/3).
  EXPECT_DOUBLE_EQ(index.idf()[0], std::log(2.5));
  EXPECT_DOUBLE_EQ(index.idf()[1], std::log(5.0 / 3.0));
  // Top-1 and an external query.
  EXPECT_EQ(index.QueryIndexed(10, 1).size(), 1u);
  const auto ext = index.Query({3, 3}, 5);
  ASSERT_EQ(ext.size(), 2u);
  EXPECT_EQ(ext[0].image_id, 13u);
  EXPECT_DOUBLE_EQ(ext[0].score, 2.0);
  EXPECT_EQ(ext[1].image_id, 14u);
}

TEST(InvertedIndex, TiesBrokenByImageId) {
  const VocabTree tree = FourWordTree();
  InvertedIndex index(tree);
  index.Add(5, {0, 1});
  index.Add(3, {0, 2});
  index.Add(4, {0, 2});
  index.Add(9, {3});
  index.Finalize();
  const auto r = index.QueryIndexed(5, 3);
  ASSERT_EQ(r.size(), 2u);
  EXPECT_EQ(r[0].image_id, 3u);
  EXPECT_EQ(r[1].image_id, 4u);
  EXPECT_EQ(r[0].score, r[1].score);
}

}  // namespace
}  // namespace psfm
