#include "features/nearest_neighbors.h"

#include <random>

#include <gtest/gtest.h>

#include "features/matcher.h"
#include "features/sift.h"
#include "testing/features_images.h"

namespace psfm {
namespace {

// Naive reference: integer squared distances, two nearest with ties to the lower index.
TwoNearest NaiveTwoNearest(const Descriptors& q, const Descriptors& db) {
  TwoNearest out;
  out.index.assign(2 * q.rows(), -1);
  out.d2.assign(2 * q.rows(), 0);
  for (Eigen::Index i = 0; i < q.rows(); ++i) {
    int64_t best[2] = {INT64_MAX, INT64_MAX};
    int idx[2] = {-1, -1};
    for (Eigen::Index j = 0; j < db.rows(); ++j) {
      int64_t d = 0;
      for (int c = 0; c < 128; ++c) {
        const int64_t diff = static_cast<int64_t>(q(i, c)) - db(j, c);
        d += diff * diff;
      }
      if (d < best[0]) {
        best[1] = best[0], idx[1] = idx[0];
        best[0] = d, idx[0] = static_cast<int>(j);
      } else if (d < best[1]) {
        best[1] = d, idx[1] = static_cast<int>(j);
      }
    }
    for (int k = 0; k < 2; ++k) {
      out.index[2 * i + k] = idx[k];
      out.d2[2 * i + k] = idx[k] < 0 ? 0.0f : static_cast<float>(best[k]);
    }
  }
  return out;
}

// Random RootSIFT-like rows (uint8, norm ~512), with some rows of b near copies of rows of a and
// some exact duplicates (ties).
void MakeDescriptors(int na, int nb, uint64_t seed, Descriptors* a, Descriptors* b) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> value(0, 255), noise(-6, 6);
  *a = Descriptors(na, 128);
  *b = Descriptors(nb, 128);
  for (int i = 0; i < na; ++i)
    for (int c = 0; c < 128; ++c) (*a)(i, c) = static_cast<uint8_t>(value(rng));
  for (int j = 0; j < nb; ++j) {
    const int src = j % na;
    for (int c = 0; c < 128; ++c) {
      const int v = j % 3 == 0 ? (*a)(src, c) + noise(rng) : value(rng);
      (*b)(j, c) = static_cast<uint8_t>(std::clamp(v, 0, 255));
    }
  }
  a->row(na - 1).setConstant(255);  // the largest values
  b->row(nb - 1) = b->row(0);  // a tie: rows 0 and nb - 1 are equally close to everything
}

// The kernels ExactTwoNearest can be asked for: the best the CPU has (AVX-512 VNNI or AVX2), the
// int16 AVX2 kernel (the best where there is no VNNI), and the portable float GEMM.
enum Kernel { kBest, kNoVnni, kFloat };
constexpr Kernel kKernels[] = {kBest, kNoVnni, kFloat};

TwoNearest Exact(const Descriptors& a, const Descriptors& b, TwoNearest* b_to_a, int block_rows,
                 Kernel kernel = kBest) {
  const FloatDescriptors fa = a.cast<float>(), fb = b.cast<float>();
  TwoNearest a_to_b;
  ExactTwoNearest(fa, SquaredRowNorms(fa), fb, SquaredRowNorms(fb), &a_to_b, b_to_a, block_rows, kernel != kFloat,
                  kernel == kBest);
  return a_to_b;
}

TEST(ExactTwoNearest, AgreesWithNaiveReferenceBothWaysForAnyBlockSize) {
  for (uint64_t seed : {1u, 2u, 3u}) {
    Descriptors a, b;
    MakeDescriptors(157, 211, seed, &a, &b);
    const TwoNearest ref12 = NaiveTwoNearest(a, b), ref21 = NaiveTwoNearest(b, a);
    for (int block_rows : {1, 16, 100, 256})
      for (Kernel kernel : kKernels) {
      TwoNearest got21;
      const TwoNearest got12 = Exact(a, b, &got21, block_rows, kernel);
      EXPECT_EQ(got12.index, ref12.index) << "seed " << seed << " block " << block_rows << " int " << kernel;
      EXPECT_EQ(got12.d2, ref12.d2);
      EXPECT_EQ(got21.index, ref21.index);
      EXPECT_EQ(got21.d2, ref21.d2);
      }
  }
}

TEST(ExactTwoNearest, OneRowSetsHaveNoSecondNeighbour) {
  Descriptors a, b;
  MakeDescriptors(5, 6, 4, &a, &b);
  TwoNearest b_to_a;
  const TwoNearest a_to_b = Exact(a.topRows(1), b, &b_to_a, 256);
  EXPECT_EQ(a_to_b.index, NaiveTwoNearest(a.topRows(1), b).index);
  for (Eigen::Index j = 0; j < b.rows(); ++j) {
    EXPECT_EQ(b_to_a.index[2 * j], 0);
    EXPECT_EQ(b_to_a.index[2 * j + 1], -1);
    EXPECT_EQ(b_to_a.d2[2 * j + 1], 0.0f);
  }
  TwoNearest empty;
  Exact(Descriptors(0, 128), b, &empty, 256);
  EXPECT_EQ(empty.index, std::vector<int>(2 * b.rows(), -1));
}

TEST(ExactTwoNearest, HandMadeDescriptorsGiveExactDistancesOnBothKernels) {
  // a0 = 10 e0, a1 = 200 e5; b0 = 0, b1 = 13 e0, b2 = 10 e1, b3 = 10 e0 + e1.
  Descriptors a = Descriptors::Zero(2, 128), b = Descriptors::Zero(4, 128);
  a(0, 0) = 10;
  a(1, 5) = 200;
  b(1, 0) = 13;
  b(2, 1) = 10;
  b(3, 0) = 10;
  b(3, 1) = 1;
  for (Kernel kernel : kKernels) {
    TwoNearest b_to_a;
    const TwoNearest a_to_b = Exact(a, b, &b_to_a, 256, kernel);
    // a0: b3 at 1, b1 at 9. a1: b0 at 40000, then b2 at 40100 (b2 before b1 and b3: 40169, 40201).
    EXPECT_EQ(a_to_b.index, (std::vector<int>{3, 1, 0, 2})) << kernel;
    EXPECT_EQ(a_to_b.d2, (std::vector<float>{1, 9, 40000, 40100})) << kernel;
    // b0: a0 (100), a1 (40000); b1: a0 (9), a1 (40169); b2: a0 (200), a1 (40100); b3: a0 (1), a1 (40101).
    EXPECT_EQ(b_to_a.index, (std::vector<int>{0, 1, 0, 1, 0, 1, 0, 1})) << kernel;
    EXPECT_EQ(b_to_a.d2, (std::vector<float>{100, 40000, 9, 40169, 200, 40100, 1, 40101})) << kernel;
  }
}

TEST(ExactTwoNearest, TiesGoToTheLowerIndexInBothDirections) {
  // b rows 3, 7 and 20 are the same; a row 2 equals them: d = 0 three times.
  Descriptors a, b;
  MakeDescriptors(9, 23, 6, &a, &b);
  b.row(7) = b.row(3);
  b.row(20) = b.row(3);
  a.row(2) = b.row(3);
  a.row(5) = a.row(2);  // and two equal rows of a: every b row sees a tie between a2 and a5
  for (Kernel kernel : kKernels) {
    TwoNearest b_to_a;
    const TwoNearest a_to_b = Exact(a, b, &b_to_a, 4, kernel);
    EXPECT_EQ(a_to_b.index[4], 3);
    EXPECT_EQ(a_to_b.index[5], 7);
    EXPECT_EQ(a_to_b.d2[4], 0.0f);
    EXPECT_EQ(a_to_b.d2[5], 0.0f);
    for (int j : {3, 7, 20}) {
      EXPECT_EQ(b_to_a.index[2 * j], 2) << j;
      EXPECT_EQ(b_to_a.index[2 * j + 1], 5) << j;
      EXPECT_EQ(b_to_a.d2[2 * j + 1], 0.0f) << j;
    }
    EXPECT_EQ(b_to_a.index, NaiveTwoNearest(b, a).index);
    EXPECT_EQ(a_to_b.index, NaiveTwoNearest(a, b).index);
  }
}

TEST(ExactTwoNearest, SizesAroundTheMicroTileAgreeWithTheNaiveReference) {
  // The AVX2 kernel works on 6 rows x 16 columns; rows and columns beyond a multiple are padding.
  uint64_t seed = 10;
  for (int na : {1, 2, 5, 6, 7, 13})
    for (int nb : {1, 2, 15, 16, 17, 33}) {
      Descriptors a, b;
      MakeDescriptors(na, nb, ++seed, &a, &b);
      const TwoNearest ref12 = NaiveTwoNearest(a, b), ref21 = NaiveTwoNearest(b, a);
      for (Kernel kernel : kKernels) {
        TwoNearest got21;
        const TwoNearest got12 = Exact(a, b, &got21, 5, kernel);
        EXPECT_EQ(got12.index, ref12.index) << na << " x " << nb << " int " << kernel;
        EXPECT_EQ(got12.d2, ref12.d2) << na << " x " << nb;
        EXPECT_EQ(got21.index, ref21.index) << na << " x " << nb << " int " << kernel;
        EXPECT_EQ(got21.d2, ref21.d2) << na << " x " << nb;
      }
    }
}

TEST(ExactTwoNearest, FastKernelsEqualTheFallbackOnLargeRandomSets) {
  // Rows with the full uint8 range (no overflow of the int32 distances) and several row blocks.
  Descriptors a, b;
  MakeDescriptors(1000, 1237, 77, &a, &b);
  TwoNearest slow21;
  const TwoNearest slow12 = Exact(a, b, &slow21, 256, kFloat);
  for (Kernel kernel : {kBest, kNoVnni}) {
    TwoNearest fast21;
    const TwoNearest fast12 = Exact(a, b, &fast21, 256, kernel);
    EXPECT_EQ(fast12.index, slow12.index) << kernel;
    EXPECT_EQ(fast12.d2, slow12.d2) << kernel;
    EXPECT_EQ(fast21.index, slow21.index) << kernel;
    EXPECT_EQ(fast21.d2, slow21.d2) << kernel;
    // Only a -> b asked for: the same a -> b.
    EXPECT_EQ(Exact(a, b, nullptr, 256, kernel).index, fast12.index) << kernel;
  }
}

TEST(ExactTwoNearest, ExtremeValuesGiveExactDistancesOnEveryKernel) {
  // All-255 and all-0 rows: the largest dot products (255 x 255 x 128) and the int8 offset of
  // the VNNI kernel at both ends of its range (0 - 128 and 255 - 128).
  Descriptors a = Descriptors::Zero(3, 128), b = Descriptors::Zero(3, 128);
  a.row(0).setConstant(255);
  b.row(1).setConstant(255);
  a(2, 7) = 128;
  b(2, 7) = 127;
  for (Kernel kernel : kKernels) {
    TwoNearest b_to_a;
    const TwoNearest a_to_b = Exact(a, b, &b_to_a, 256, kernel);
    const float full = 128.0f * 255 * 255;
    // a0: b1 at 0, then b2 (127 at dim 7: 127 x 255^2 + 128^2) before b0 (full).
    EXPECT_EQ(a_to_b.index, (std::vector<int>{1, 2, 0, 2, 2, 0})) << kernel;
    EXPECT_EQ(a_to_b.d2, (std::vector<float>{0, 127.0f * 255 * 255 + 128 * 128, 0, 127 * 127, 1, 128 * 128}))
        << kernel;
    EXPECT_EQ(b_to_a.d2[0], 0.0f) << kernel;        // b0 = a1
    EXPECT_EQ(b_to_a.d2[2], 0.0f) << kernel;        // b1 = a0
    EXPECT_EQ(b_to_a.d2[4], 1.0f) << kernel;        // b2: a2 at 1
    // b1: then a2 (127 x 255^2 + 127^2) before a1 (all zero, full).
    EXPECT_EQ(b_to_a.index[3], 2) << kernel;
    EXPECT_EQ(b_to_a.d2[3], 127.0f * 255 * 255 + 127 * 127) << kernel;
    EXPECT_LT(b_to_a.d2[3], full) << kernel;
  }
}

TEST(ExactTwoNearest, OneColumnSetHasNoSecondNeighbour) {
  Descriptors a, b;
  MakeDescriptors(8, 3, 5, &a, &b);
  for (Kernel kernel : kKernels) {
    TwoNearest b_to_a;
    const TwoNearest a_to_b = Exact(a, b.topRows(1), &b_to_a, 256, kernel);
    for (Eigen::Index i = 0; i < a.rows(); ++i) {
      EXPECT_EQ(a_to_b.index[2 * i], 0);
      EXPECT_EQ(a_to_b.index[2 * i + 1], -1);
      EXPECT_EQ(a_to_b.d2[2 * i + 1], 0.0f);
    }
    EXPECT_EQ(b_to_a.index, NaiveTwoNearest(b.topRows(1), a).index);
    EXPECT_EQ(b_to_a.d2, NaiveTwoNearest(b.topRows(1), a).d2);
  }
}

// Real-like descriptors: SIFT of a rendered texture and of its warped copy.
struct RenderedPair {
  SiftFeatures f1, f2;
};
const RenderedPair& Rendered() {
  static const RenderedPair pair = [] {
    const GrayImage image1 = testing::MakeTexturedImage(400, 300, 11);
    Eigen::Matrix3d H;
    H << 0.95, -0.12, 20, 0.12, 0.95, -8, 5e-5, 2e-5, 1;
    const GrayImage image2 = testing::WarpImage(image1, H, 400, 300);
    SiftOptions sift;
    sift.max_num_features = 1200;
    return RenderedPair{ExtractSift(image1, sift), ExtractSift(image2, sift)};
  }();
  return pair;
}

TEST(MatchFeatures, ExactEngineEqualsNaiveMutualRatioTestOnRenderedImages) {
  const RenderedPair& r = Rendered();
  ASSERT_GT(r.f1.descriptors.rows(), 500);
  const FeatureMatchingOptions options;  // default engine
  ASSERT_EQ(options.engine, MatcherEngine::kExact);
  const TwoNearest n12 = NaiveTwoNearest(r.f1.descriptors, r.f2.descriptors);
  const TwoNearest n21 = NaiveTwoNearest(r.f2.descriptors, r.f1.descriptors);
  const double max_d2 = std::pow(options.max_distance * 512, 2), r2 = options.max_ratio * options.max_ratio;
  auto best = [&](const TwoNearest& n, size_t i) {
    if (n.index[2 * i] < 0 || n.d2[2 * i] > max_d2) return -1;
    if (n.index[2 * i + 1] >= 0 && !(n.d2[2 * i] < r2 * n.d2[2 * i + 1])) return -1;
    return n.index[2 * i];
  };
  std::vector<FeatureMatch> expected;
  for (size_t i = 0; i < n12.index.size() / 2; ++i) {
    const int j = best(n12, i);
    if (j >= 0 && best(n21, static_cast<size_t>(j)) == static_cast<int>(i))
      expected.push_back({static_cast<point2D_t>(i), static_cast<point2D_t>(j)});
  }
  ASSERT_GT(expected.size(), 200u);
  EXPECT_EQ(MatchDescriptors(r.f1.descriptors, r.f2.descriptors, options), expected);
}

TEST(MatchFeatures, FlannRecallAgainstExactOnRenderedImages) {
  // The approximate engine at its defaults finds >= 95% of the exact engine's matches.
  const RenderedPair& r = Rendered();
  const std::vector<FeatureMatch> exact = MatchDescriptors(r.f1.descriptors, r.f2.descriptors, {});
  FeatureMatchingOptions flann;
  flann.engine = MatcherEngine::kFlann;
  const std::vector<FeatureMatch> approx = MatchDescriptors(r.f1.descriptors, r.f2.descriptors, flann);
  size_t found = 0;
  for (const FeatureMatch& m : exact) found += std::count(approx.begin(), approx.end(), m);
  ASSERT_GT(exact.size(), 200u);
  EXPECT_GE(static_cast<double>(found) / exact.size(), 0.95);
}

}  // namespace
}  // namespace psfm
