#include "geometry/ransac.h"

#include <cmath>

#include <gtest/gtest.h>

#include "core/check.h"

namespace psfm {
namespace {

// Mock estimator: 1-D line y = a x + b through 2 points, least squares on more.
struct LineEstimator {
  struct Model {
    double a = 0, b = 0;
  };
  static constexpr size_t kMinNumSamples = 2;
  std::vector<double> x, y;
  mutable int num_estimate_calls = 0;

  size_t NumData() const { return x.size(); }
  std::vector<Model> Estimate(const std::vector<size_t>& sample) const {
    ++num_estimate_calls;
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (size_t i : sample) {
      sx += x[i]; sy += y[i]; sxx += x[i] * x[i]; sxy += x[i] * y[i];
    }
    const double n = static_cast<double>(sample.size());
    const double det = n * sxx - sx * sx;
    if (std::abs(det) < 1e-12) return {};
    Model m;
    m.a = (n * sxy - sx * sy) / det;
    m.b = (sy - m.a * sx) / n;
    return {m};
  }
  void Residuals(const Model& m, std::vector<double>* r2) const {
    r2->resize(x.size());
    for (size_t i = 0; i < x.size(); ++i) {
      const double r = y[i] - (m.a * x[i] + m.b);
      (*r2)[i] = r * r;
    }
  }
};

// y = 2x + 1 on x = 0..9, with points 3 and 7 moved far off the line.
LineEstimator HandMadeLine() {
  LineEstimator e;
  for (int i = 0; i < 10; ++i) {
    e.x.push_back(i);
    e.y.push_back(2.0 * i + 1.0);
  }
  e.y[3] += 10;
  e.y[7] -= 25;
  return e;
}

TEST(Ransac, ExactInlierSetOnHandMadeLine) {
  const LineEstimator e = HandMadeLine();
  RansacOptions options;
  options.max_error = 0.1;
  options.seed = 3;
  const auto report = Ransac(options, e);
  ASSERT_TRUE(report.success);
  EXPECT_EQ(report.num_inliers, 8u);
  const std::vector<char> expected = {1, 1, 1, 0, 1, 1, 1, 0, 1, 1};
  EXPECT_EQ(report.inlier_mask, expected);
  EXPECT_NEAR(report.model.a, 2.0, 1e-12);
  EXPECT_NEAR(report.model.b, 1.0, 1e-12);
  EXPECT_GE(report.num_iterations, options.min_iterations);
}

TEST(Ransac, NoisyLineWithHalfOutliers) {
  LineEstimator e;
  Rng rng = MakeRng(11);
  std::normal_distribution<double> noise(0, 0.05);
  std::uniform_real_distribution<double> uni(-50, 50);
  for (int i = 0; i < 400; ++i) {
    const double x = uni(rng);
    e.x.push_back(x);
    e.y.push_back(i % 2 == 0 ? -0.5 * x + 3 + noise(rng) : uni(rng));
  }
  RansacOptions options;
  options.max_error = 0.2;
  const auto report = Ransac(options, e);
  ASSERT_TRUE(report.success);
  EXPECT_NEAR(report.model.a, -0.5, 1e-3);
  EXPECT_NEAR(report.model.b, 3.0, 1e-2);
  for (size_t i = 0; i < e.x.size(); i += 2) EXPECT_TRUE(report.inlier_mask[i]) << i;
  EXPECT_GE(report.num_inliers, 200u);
  EXPECT_LE(report.num_inliers, 210u);  // a few random points fall on the line by chance
  // Adaptive count: about log(1e-4)/log(1 - 0.25) = 33 iterations, far from the cap.
  EXPECT_LT(report.num_iterations, 200);
}

TEST(Ransac, DeterministicForSeed) {
  LineEstimator e;
  Rng rng = MakeRng(5);
  std::uniform_real_distribution<double> uni(-10, 10);
  for (int i = 0; i < 100; ++i) {
    e.x.push_back(uni(rng));
    e.y.push_back(i % 3 == 0 ? e.x.back() : uni(rng));
  }
  RansacOptions options;
  options.max_error = 0.5;
  options.refit_on_inliers = false;
  options.seed = 42;
  const auto a = Ransac(options, e);
  const auto b = Ransac(options, e);
  EXPECT_EQ(a.inlier_mask, b.inlier_mask);
  EXPECT_EQ(a.num_iterations, b.num_iterations);
  EXPECT_EQ(a.model.a, b.model.a);
  EXPECT_EQ(a.model.b, b.model.b);
}

TEST(Ransac, TooFewDataFail) {
  LineEstimator e;
  e.x = {1.0};
  e.y = {2.0};
  const auto report = Ransac(RansacOptions{}, e);
  EXPECT_FALSE(report.success);
  EXPECT_EQ(report.inlier_mask.size(), 1u);
  EXPECT_EQ(report.num_iterations, 0);
}

TEST(Ransac, DegenerateDataFail) {
  // All x equal: no line model can be estimated.
  LineEstimator e;
  e.x = {1, 1, 1, 1, 1};
  e.y = {1, 2, 3, 4, 5};
  RansacOptions options;
  options.max_iterations = 50;
  const auto report = Ransac(options, e);
  EXPECT_FALSE(report.success);
  EXPECT_EQ(report.num_inliers, 0u);
  EXPECT_EQ(report.num_iterations, 50);
}

TEST(Ransac, RefitImprovesModel) {
  LineEstimator e = HandMadeLine();
  for (size_t i = 0; i < e.y.size(); ++i) e.y[i] += (i % 2 == 0 ? 0.01 : -0.01);
  RansacOptions options;
  options.max_error = 0.1;
  const auto refit = Ransac(options, e);
  options.refit_on_inliers = false;
  const auto plain = Ransac(options, e);
  ASSERT_TRUE(refit.success && plain.success);
  EXPECT_EQ(refit.num_inliers, 8u);
  // The refit is the least-squares line through exactly the 8 inliers (all but 3 and 7),
  // computed here independently by the normal equations.
  double sx = 0, sy = 0, sxx = 0, sxy = 0, n = 0;
  for (size_t i = 0; i < e.x.size(); ++i) {
    if (i == 3 || i == 7) continue;
    sx += e.x[i]; sy += e.y[i]; sxx += e.x[i] * e.x[i]; sxy += e.x[i] * e.y[i]; n += 1;
  }
  const double a = (n * sxy - sx * sy) / (n * sxx - sx * sx), b = (sy - a * sx) / n;
  EXPECT_NEAR(refit.model.a, a, 1e-12);
  EXPECT_NEAR(refit.model.b, b, 1e-12);
  // The minimal-sample model differs from it (so a refit that changed nothing would fail above),
  // and its inlier residual sum is strictly larger.
  EXPECT_GT(std::abs(plain.model.a - a) + std::abs(plain.model.b - b), 1e-4);
  auto inlier_sse = [&](const LineEstimator::Model& m) {
    std::vector<double> r2;
    e.Residuals(m, &r2);
    double sum = 0;
    for (size_t i = 0; i < r2.size(); ++i) sum += (i == 3 || i == 7) ? 0 : r2[i];
    return sum;
  };
  EXPECT_LT(inlier_sse(refit.model), inlier_sse(plain.model) - 1e-6);
}

TEST(RansacRequiredIterations, KnownValues) {
  // log(0.01) / log(1 - 0.5^2) = 16.008 -> 17
  EXPECT_EQ(RansacRequiredIterations(0.5, 2, 0.99, 1000), 17);
  EXPECT_EQ(RansacRequiredIterations(1.0, 5, 0.99, 1000), 1);
  EXPECT_EQ(RansacRequiredIterations(0.01, 5, 0.9999, 1000), 1000);
  EXPECT_EQ(RansacRequiredIterations(0.0, 5, 0.9999, 77), 77);
}

TEST(RansacOptions, CheckNamesField) {
  RansacOptions o;
  EXPECT_NO_THROW(o.Check());
  o.confidence = 1.0;
  try {
    o.Check();
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("confidence"), std::string::npos);
  }
  o = RansacOptions{};
  o.max_error = 0;
  EXPECT_THROW(o.Check(), InputError);
  o = RansacOptions{};
  o.min_iterations = o.max_iterations + 1;
  EXPECT_THROW(o.Check(), InputError);
}

}  // namespace
}  // namespace psfm
