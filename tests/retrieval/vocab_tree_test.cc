#include "retrieval/vocab_tree.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <cmath>
#include <random>
#include <set>

#include <unistd.h>

#include "core/check.h"
#include "testing/retrieval_synthetic.h"

namespace psfm {
namespace {

namespace fs = std::filesystem;

// `num_words` random centres (from `seed`) with `copies` noisy copies each.
FloatDescriptors ClusteredDescriptors(int num_words, int copies, float sigma, uint64_t seed,
                                      unsigned noise_seed = 0) {
  std::mt19937 rng(noise_seed);
  std::normal_distribution<float> noise(0.f, sigma);
  FloatDescriptors d(num_words * copies, 128);
  for (int w = 0; w < num_words; ++w) {
    // A concrete type: `auto` would keep a cast expression of the destroyed temporary.
    const Eigen::Matrix<float, 1, 128> center = testing::RandomRootSiftDescriptor(seed, w).cast<float>();
    for (int c = 0; c < copies; ++c) {
      for (int k = 0; k < 128; ++k) d(w * copies + c, k) = center[k] + noise(rng);
    }
  }
  return d;
}

VocabTree SmallTree() {
  VocabTreeOptions o;
  o.branching = 4;
  o.depth = 3;
  o.seed = 11;
  return VocabTree::Train(ClusteredDescriptors(40, 20, 3.f, 1), o);
}

fs::path TempDir() {
  const fs::path dir = fs::temp_directory_path() / ("psfm_vocab_tree_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir;
}

TEST(VocabTree, TrainedStructureIsConsistent) {
  const VocabTree tree = SmallTree();
  EXPECT_GT(tree.NumWords(), 16u);
  EXPECT_LE(tree.NumWords(), 64u);
  size_t leaves = 0;
  for (const VocabTreeNode& n : tree.nodes()) {
    leaves += n.first_child < 0 ? 1 : 0;
    EXPECT_LE(n.num_children, 4);
  }
  EXPECT_EQ(leaves, tree.NumWords());
  for (double w : tree.idf()) EXPECT_EQ(w, 1.0);
}

TEST(VocabTree, NoisyCopiesOfAWordShareTheLeaf) {
  const VocabTree tree = SmallTree();
  const FloatDescriptors test = ClusteredDescriptors(40, 5, 3.f, 1, 99);  // same centres, new noise
  int agree = 0;
  for (int w = 0; w < 40; ++w) {
    const word_t first = tree.Quantize(test.row(w * 5).data());
    for (int c = 1; c < 5; ++c) agree += tree.Quantize(test.row(w * 5 + c).data()) == first ? 1 : 0;
  }
  // 40 blobs over <= 64 leaves: hierarchical k-means may split a few blobs between leaves.
  EXPECT_GE(agree, 0.75 * 40 * 4);
}

TEST(VocabTree, OneLevelTreeSeparatesBlobsExactly) {
  VocabTreeOptions o;
  o.branching = 8;
  o.depth = 1;
  const VocabTree tree = VocabTree::Train(ClusteredDescriptors(8, 20, 3.f, 2), o);
  ASSERT_EQ(tree.NumWords(), 8u);
  const FloatDescriptors test = ClusteredDescriptors(8, 10, 3.f, 2, 98);
  std::set<word_t> words;
  for (int w = 0; w < 8; ++w) {
    const word_t first = tree.Quantize(test.row(w * 10).data());
    words.insert(first);
    for (int c = 1; c < 10; ++c) EXPECT_EQ(tree.Quantize(test.row(w * 10 + c).data()), first);
  }
  EXPECT_EQ(words.size(), 8u);
}

TEST(VocabTree, DistinctWordsMostlyDifferentLeaves) {
  const VocabTree tree = SmallTree();
  const FloatDescriptors test = ClusteredDescriptors(40, 1, 0.f, 1);
  std::set<word_t> words;
  for (int w = 0; w < 40; ++w) words.insert(tree.Quantize(test.row(w).data()));
  EXPECT_GE(words.size(), 25u);  // 40 centres into <= 64 leaves
}

TEST(VocabTree, TrainingIsDeterministic) {
  const VocabTree a = SmallTree();
  const VocabTree b = SmallTree();
  ASSERT_EQ(a.NumNodes(), b.NumNodes());
  EXPECT_TRUE(a.centroids() == b.centroids());
}

TEST(VocabTree, ComputeIdfMatchesDefinition) {
  VocabTree tree = SmallTree();
  // 4 images: word 0 in all (idf 0), word 1 in one (idf ln 4), word 2 in two (ln 2).
  tree.ComputeIdf({{0, 1, 1}, {0, 2}, {0, 2}, {0}});
  EXPECT_DOUBLE_EQ(tree.idf()[0], 0.0);
  EXPECT_DOUBLE_EQ(tree.idf()[1], std::log(4.0));
  EXPECT_DOUBLE_EQ(tree.idf()[2], std::log(2.0));
  EXPECT_DOUBLE_EQ(tree.idf()[3], 0.0);  // in no image
}

TEST(VocabTree, SaveLoadRoundTripIsExact) {
  VocabTree tree = SmallTree();
  tree.ComputeIdf({{0, 1}, {1, 2, 3}});
  const fs::path path = TempDir() / "tree.bin";
  tree.Write(path.string());
  const VocabTree loaded = VocabTree::Read(path.string());
  EXPECT_EQ(loaded.branching(), 4);
  EXPECT_EQ(loaded.depth(), 3);
  ASSERT_EQ(loaded.NumNodes(), tree.NumNodes());
  EXPECT_TRUE(loaded.centroids() == tree.centroids());
  EXPECT_EQ(loaded.idf(), tree.idf());
  for (size_t i = 0; i < tree.NumNodes(); ++i) {
    EXPECT_EQ(loaded.nodes()[i].first_child, tree.nodes()[i].first_child);
    EXPECT_EQ(loaded.nodes()[i].num_children, tree.nodes()[i].num_children);
    EXPECT_EQ(loaded.nodes()[i].word_id, tree.nodes()[i].word_id);
  }
  const FloatDescriptors test = ClusteredDescriptors(40, 3, 5.f, 9, 97);
  EXPECT_EQ(loaded.Quantize(test), tree.Quantize(test));
  fs::remove_all(path.parent_path());
}

void ExpectInputErrorNaming(const std::string& path) {
  try {
    VocabTree::Read(path);
    FAIL() << "no InputError for " << path;
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
}

TEST(VocabTree, CorruptFilesAreRejected) {
  const VocabTree tree = SmallTree();
  const fs::path dir = TempDir();
  const fs::path good = dir / "good.bin";
  tree.Write(good.string());
  std::ifstream in(good, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto write = [&](const std::string& name, const std::string& content) {
    const fs::path p = dir / name;
    std::ofstream(p, std::ios::binary) << content;
    return p.string();
  };
  ExpectInputErrorNaming((dir / "missing.bin").string());
  ExpectInputErrorNaming(write("empty.bin", ""));
  ExpectInputErrorNaming(write("magic.bin", "NOTATREE" + bytes.substr(8)));
  std::string version = bytes;
  version[8] = 7;  // version field
  ExpectInputErrorNaming(write("version.bin", version));
  ExpectInputErrorNaming(write("truncated.bin", bytes.substr(0, bytes.size() - 5)));
  ExpectInputErrorNaming(write("truncated_header.bin", bytes.substr(0, 20)));
  ExpectInputErrorNaming(write("trailing.bin", bytes + "xx"));
  std::string bad_child = bytes;
  bad_child[28] = 0x7f;  // root first_child -> out of range
  ExpectInputErrorNaming(write("bad_child.bin", bad_child));
  fs::remove_all(dir);
}

TEST(VocabTree, BadOptionsThrow) {
  VocabTreeOptions o;
  o.branching = 1;
  EXPECT_THROW(o.Check(), InputError);
  o = {};
  o.depth = 0;
  EXPECT_THROW(o.Check(), InputError);
}

}  // namespace
}  // namespace psfm
