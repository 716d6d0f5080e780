// One templated RANSAC for every estimator in psfm (LO-RANSAC-style final refit on inliers).
//
// Estimator concept:
//   struct MyEstimator {
//     using Model = ...;
//     static constexpr size_t kMinNumSamples = N;
//     size_t NumData() const;
//     // Minimal (or non-minimal) solve on the given data indices; may return 0..k models.
//     std::vector<Model> Estimate(const std::vector<size_t>& sample) const;
//     // Squared residual of every datum under the model (unit chosen by the estimator,
//     // compared against max_error^2).
//     void Residuals(const Model& model, std::vector<double>* squared_residuals) const;
//   };
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/fields.h"

namespace psfm {

struct RansacOptions {
  double max_error = 4.0;          // inlier threshold, in the estimator's residual unit
  double confidence = 0.9999;      // probability of sampling one all-inlier set
  double min_inlier_ratio = 0.05;  // assumed lower bound, caps the number of iterations
  int min_iterations = 20;
  int max_iterations = 10000;
  uint64_t seed = 0;               // deterministic sampling stream
  bool refit_on_inliers = true;    // re-estimate on all inliers of the best model (non-minimal)
  // Success needs at least max(min_num_inliers, kMinNumSamples + 1) inliers (count): a model
  // supported only by its own minimal sample is never reported as verified.
  size_t min_num_inliers = 0;

  // Throws InputError naming the first bad field (max_error > 0, confidence in (0, 1),
  // min_inlier_ratio in (0, 1], 0 <= min_iterations <= max_iterations, max_iterations >= 1).
  void Check() const;
};

// The field list (core/fields.h): CLI flags, round-trip test.
PSFM_VISIT_FIELDS(RansacOptions) {
  PSFM_FIELD(max_error);
  PSFM_FIELD(confidence);
  PSFM_FIELD(min_inlier_ratio);
  PSFM_FIELD(min_iterations);
  PSFM_FIELD(max_iterations);
  PSFM_FIELD(seed);
  PSFM_FIELD(refit_on_inliers);
  PSFM_FIELD(min_num_inliers);
}

// Number of iterations needed to draw one all-inlier minimal sample of size `sample_size` with
// probability `confidence` when a fraction `inlier_ratio` of the data are inliers:
//   k = log(1 - confidence) / log(1 - inlier_ratio^sample_size)   (Fischler & Bolles 1981).
// Clamped to [0, max_iterations].
int RansacRequiredIterations(double inlier_ratio, size_t sample_size, double confidence, int max_iterations);

template <typename Model>
struct RansacReport {
  bool success = false;
  Model model{};
  std::vector<char> inlier_mask;  // one entry per datum
  size_t num_inliers = 0;
  int num_iterations = 0;
};

template <typename Estimator>
RansacReport<typename Estimator::Model> Ransac(const RansacOptions& options, const Estimator& estimator);

}  // namespace psfm

#include "geometry/ransac_impl.h"
