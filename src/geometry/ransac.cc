#include "geometry/ransac.h"

#include <cmath>
#include <limits>

#include "core/check.h"

namespace psfm {

void RansacOptions::Check() const {
  if (!(max_error > 0)) throw InputError("RansacOptions.max_error must be > 0");
  if (!(confidence > 0 && confidence < 1)) throw InputError("RansacOptions.confidence must be in (0, 1)");
  if (!(min_inlier_ratio > 0 && min_inlier_ratio <= 1))
    throw InputError("RansacOptions.min_inlier_ratio must be in (0, 1]");
  if (max_iterations < 1) throw InputError("RansacOptions.max_iterations must be >= 1");
  if (min_iterations < 0 || min_iterations > max_iterations)
    throw InputError("RansacOptions.min_iterations must be in [0, max_iterations]");
}

int RansacRequiredIterations(double inlier_ratio, size_t sample_size, double confidence, int max_iterations) {
  if (inlier_ratio <= 0) return max_iterations;
  const double p_good_sample = std::pow(std::min(inlier_ratio, 1.0), static_cast<double>(sample_size));
  if (p_good_sample >= 1.0) return std::min(1, max_iterations);
  const double denom = std::log1p(-p_good_sample);  // log(1 - w^m) < 0
  if (!(denom < 0)) return max_iterations;
  const double k = std::ceil(std::log1p(-confidence) / denom);
  if (!(k < static_cast<double>(max_iterations))) return max_iterations;
  return std::max(0, static_cast<int>(k));
}

}  // namespace psfm
