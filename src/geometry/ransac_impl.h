// Implementation of Ransac() declared in geometry/ransac.h.
//
// Plain RANSAC (Fischler & Bolles 1981) with an adaptive iteration count, inlier-count scoring
// (ties broken by the sum of inlier residuals), and a final LO-style refit: the estimator is
// called on all inliers of the best model, and the refit is kept while it does not lose inliers.
// Sampling draws from one deterministic stream MakeRng(options.seed): equal inputs and seed give
// equal results on every platform (mt19937_64 is fully specified; no std distributions are used).
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <vector>

#include "core/check.h"
#include "core/random.h"

namespace psfm {
namespace ransac_internal {

// Uniform integer in [0, n) from a 64-bit generator (modulo bias < n / 2^64, negligible).
inline size_t UniformIndex(Rng* rng, size_t n) { return static_cast<size_t>((*rng)() % n); }

// Draws `k` distinct indices of [0, n) by a partial Fisher–Yates shuffle of `pool` (size n).
inline void DrawSample(Rng* rng, size_t k, std::vector<size_t>* pool, std::vector<size_t>* sample) {
  const size_t n = pool->size();
  sample->resize(k);
  for (size_t i = 0; i < k; ++i) {
    const size_t j = i + UniformIndex(rng, n - i);
    std::swap((*pool)[i], (*pool)[j]);
    (*sample)[i] = (*pool)[i];
  }
}

// Score of a model: inlier count (more is better), then sum of inlier squared residuals.
struct Score {
  size_t num_inliers = 0;
  double residual_sum = std::numeric_limits<double>::infinity();
  bool BetterThan(const Score& other) const {
    if (num_inliers != other.num_inliers) return num_inliers > other.num_inliers;
    return residual_sum < other.residual_sum;
  }
};

inline Score ScoreResiduals(const std::vector<double>& squared_residuals, double max_sq_error,
                            std::vector<char>* mask) {
  Score score;
  score.residual_sum = 0;
  mask->assign(squared_residuals.size(), 0);
  for (size_t i = 0; i < squared_residuals.size(); ++i) {
    const double r2 = squared_residuals[i];
    if (r2 <= max_sq_error) {  // NaN residuals are never inliers
      (*mask)[i] = 1;
      ++score.num_inliers;
      score.residual_sum += r2;
    }
  }
  return score;
}

// Evaluates every model, keeping the best one (and its mask) if it beats *best.
template <typename Estimator>
bool KeepBest(const Estimator& estimator, const std::vector<typename Estimator::Model>& models,
              double max_sq_error, Score* best, typename Estimator::Model* best_model,
              std::vector<char>* best_mask) {
  std::vector<double> residuals;
  std::vector<char> mask;
  bool improved = false;
  for (const auto& model : models) {
    residuals.clear();
    estimator.Residuals(model, &residuals);
    PSFM_CHECK(residuals.size() == estimator.NumData());
    const Score score = ScoreResiduals(residuals, max_sq_error, &mask);
    if (score.BetterThan(*best)) {
      *best = score;
      *best_model = model;
      best_mask->swap(mask);
      improved = true;
    }
  }
  return improved;
}

}  // namespace ransac_internal

template <typename Estimator>
RansacReport<typename Estimator::Model> Ransac(const RansacOptions& options, const Estimator& estimator) {
  using namespace ransac_internal;
  using Model = typename Estimator::Model;
  options.Check();
  constexpr size_t kSampleSize = Estimator::kMinNumSamples;
  static_assert(kSampleSize > 0, "an estimator needs at least one sample");

  RansacReport<Model> report;
  const size_t num_data = estimator.NumData();
  report.inlier_mask.assign(num_data, 0);
  if (num_data < kSampleSize) return report;

  const double max_sq_error = options.max_error * options.max_error;
  // Iteration cap from the assumed worst inlier ratio; lowered as better models appear.
  const int cap = std::max(options.min_iterations,
                           RansacRequiredIterations(options.min_inlier_ratio, kSampleSize, options.confidence,
                                                    options.max_iterations));
  int needed = cap;

  Rng rng = MakeRng(options.seed);
  std::vector<size_t> pool(num_data);
  std::iota(pool.begin(), pool.end(), size_t{0});
  std::vector<size_t> sample;
  Score best;
  best.num_inliers = 0;
  Model best_model{};
  std::vector<char> best_mask(num_data, 0);

  int iter = 0;
  for (; iter < needed; ++iter) {
    DrawSample(&rng, kSampleSize, &pool, &sample);
    const std::vector<Model> models = estimator.Estimate(sample);
    if (!KeepBest(estimator, models, max_sq_error, &best, &best_model, &best_mask)) continue;
    const double ratio = static_cast<double>(best.num_inliers) / static_cast<double>(num_data);
    needed = std::min(cap, std::max(options.min_iterations,
                                    RansacRequiredIterations(ratio, kSampleSize, options.confidence,
                                                             options.max_iterations)));
  }
  report.num_iterations = iter;
  const size_t min_num_inliers = std::max(options.min_num_inliers, kSampleSize + 1);
  if (best.num_inliers < min_num_inliers) return report;

  if (options.refit_on_inliers) {
    // A few rounds: refit on the current inliers while the inlier set keeps improving.
    for (int round = 0; round < 4; ++round) {
      std::vector<size_t> inliers;
      inliers.reserve(best.num_inliers);
      for (size_t i = 0; i < num_data; ++i)
        if (best_mask[i]) inliers.push_back(i);
      const std::vector<Model> refits = estimator.Estimate(inliers);
      // A refit that keeps the inlier count but lowers the residual sum also counts as better.
      const size_t before = best.num_inliers;
      if (!KeepBest(estimator, refits, max_sq_error, &best, &best_model, &best_mask)) break;
      if (best.num_inliers == before) break;
    }
  }

  report.success = true;
  report.model = best_model;
  report.inlier_mask = best_mask;
  report.num_inliers = best.num_inliers;
  return report;
}

}  // namespace psfm
