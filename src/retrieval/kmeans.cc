#include "retrieval/kmeans.h"

#include <algorithm>
#include <limits>

#include "core/check.h"
#include "core/random.h"
#include "core/thread_pool.h"

namespace psfm {
namespace {

using Row = Eigen::Map<const Eigen::Matrix<float, 1, 128>>;

constexpr size_t kAssignChunk = 2048;  // points per parallel work item

float SquaredDistance(const float* a, const float* b) { return (Row(a) - Row(b)).squaredNorm(); }

// k-means++ (Arthur & Vassilvitskii 2007): first centre uniform, then proportional to D^2.
FloatDescriptors SeedPlusPlus(const FloatDescriptors& data, const std::vector<uint32_t>& indices, int k,
                              uint64_t seed) {
  Rng rng = MakeRng(seed);
  const size_t n = indices.size();
  FloatDescriptors centers(k, 128);
  std::vector<double> d2(n, std::numeric_limits<double>::max());
  std::uniform_int_distribution<size_t> pick(0, n - 1);
  size_t chosen = pick(rng);
  int num_centers = 0;
  for (;;) {
    centers.row(num_centers++) = data.row(indices[chosen]);
    if (num_centers == k) break;
    double total = 0;
    for (size_t i = 0; i < n; ++i) {
      const float* c = centers.row(num_centers - 1).data();
      d2[i] = std::min<double>(d2[i], SquaredDistance(data.row(indices[i]).data(), c));
      total += d2[i];
    }
    if (total <= 0) break;  // every point coincides with a centre: fewer distinct points than k
    std::uniform_real_distribution<double> u(0.0, total);
    const double target = u(rng);
    double acc = 0;
    chosen = n - 1;
    for (size_t i = 0; i < n; ++i) {
      acc += d2[i];
      if (acc >= target && d2[i] > 0) {
        chosen = i;
        break;
      }
    }
  }
  return centers.topRows(num_centers);
}

}  // namespace

int NearestCentroid(const FloatDescriptors& centroids, int begin, int end, const float* x) {
  int best = begin;
  float best_d = std::numeric_limits<float>::max();
  for (int c = begin; c < end; ++c) {
    const float d = SquaredDistance(centroids.row(c).data(), x);
    if (d < best_d) {
      best_d = d;
      best = c;
    }
  }
  return best;
}

KMeansResult KMeans(const FloatDescriptors& data, const std::vector<uint32_t>& indices,
                    const KMeansOptions& options) {
  PSFM_CHECK(!indices.empty());
  PSFM_CHECK(options.num_clusters >= 1 && options.max_iterations >= 1);
  const size_t n = indices.size();
  KMeansResult result;
  result.centroids = SeedPlusPlus(data, indices, options.num_clusters, options.seed);
  const int k = static_cast<int>(result.centroids.rows());
  result.assignment.assign(n, 0);
  const size_t num_chunks = (n + kAssignChunk - 1) / kAssignChunk;
  for (int iter = 0; iter < options.max_iterations; ++iter) {
    ParallelFor(0, num_chunks, options.num_threads, [&](size_t chunk) {
      const size_t end = std::min(n, (chunk + 1) * kAssignChunk);
      for (size_t i = chunk * kAssignChunk; i < end; ++i) {
        result.assignment[i] = NearestCentroid(result.centroids, 0, k, data.row(indices[i]).data());
      }
    });
    Eigen::MatrixXd sums = Eigen::MatrixXd::Zero(k, 128);
    std::vector<int> counts(k, 0);
    for (size_t i = 0; i < n; ++i) {
      sums.row(result.assignment[i]) += data.row(indices[i]).cast<double>();
      ++counts[result.assignment[i]];
    }
    double max_shift = 0;
    for (int c = 0; c < k; ++c) {
      if (counts[c] == 0) continue;  // empty cluster keeps its centre (dropped by the caller)
      const Eigen::Matrix<float, 1, 128> mean = (sums.row(c) / counts[c]).cast<float>();
      max_shift = std::max<double>(max_shift, (mean - result.centroids.row(c)).norm());
      result.centroids.row(c) = mean;
    }
    result.sizes = counts;
    result.iterations = iter + 1;
    if (max_shift <= options.convergence_tol) break;
  }
  // Final assignment against the final centres, so that assignment and centroids agree.
  ParallelFor(0, num_chunks, options.num_threads, [&](size_t chunk) {
    const size_t end = std::min(n, (chunk + 1) * kAssignChunk);
    for (size_t i = chunk * kAssignChunk; i < end; ++i) {
      result.assignment[i] = NearestCentroid(result.centroids, 0, k, data.row(indices[i]).data());
    }
  });
  result.sizes.assign(k, 0);
  for (int a : result.assignment) ++result.sizes[a];
  return result;
}

}  // namespace psfm
