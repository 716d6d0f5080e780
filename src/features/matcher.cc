// FLANN adapter (the only file that includes FLANN). It uses the FLANN copy that ships with
// OpenCV (cvflann, FLANN 1.6 algorithms) instead of Debian's libflann 1.9: libflann's k-d tree
// build shuffles with std::random_device, so its trees (and approximate matches) differ from
// run to run; cvflann draws from std::rand and cv::theRNG(), which we seed per image.
#include "features/matcher.h"

#include <cmath>
#include <cstdlib>
#include <mutex>

#include <opencv2/core.hpp>
#include <opencv2/flann.hpp>

#include "core/check.h"
#include "core/random.h"

namespace psfm {

const char* MatcherEngineName(MatcherEngine engine) {
  return engine == MatcherEngine::kFlann ? "flann" : "exact";
}

MatcherEngine ParseMatcherEngine(const std::string& name) {
  if (name == "exact") return MatcherEngine::kExact;
  if (name == "flann") return MatcherEngine::kFlann;
  throw InputError("matcher engine '" + name + "' is not one of: exact, flann");
}

void FeatureMatchingOptions::Check() const {
  if (!(max_ratio > 0 && max_ratio <= 1)) throw InputError("FeatureMatchingOptions.max_ratio must be in (0, 1]");
  if (!(max_distance > 0)) throw InputError("FeatureMatchingOptions.max_distance must be > 0");
  if (num_trees < 1 || num_trees > 64) throw InputError("FeatureMatchingOptions.num_trees must be in [1, 64]");
  if (num_checks < 1) throw InputError("FeatureMatchingOptions.num_checks must be >= 1");
}

struct FeatureIndex::Impl {
  FloatDescriptors data;
  Eigen::VectorXf norms;
  std::unique_ptr<cvflann::Index<cvflann::L2<float>>> index;
};

namespace {
// cvflann draws its tree randomisation from std::rand() (global) and cv::theRNG() (per thread);
// seeding both and building under one lock makes every tree a function of (seed, stream) only.
std::mutex& FlannBuildMutex() {
  static std::mutex mutex;
  return mutex;
}
}  // namespace

FeatureIndex::FeatureIndex(const Descriptors& descriptors, const FeatureMatchingOptions& options, uint64_t stream)
    : impl_(new Impl) {
  impl_->data = descriptors.cast<float>();
  impl_->norms = SquaredRowNorms(impl_->data);
  if (impl_->data.rows() < 2 || options.engine != MatcherEngine::kFlann) return;
  cvflann::Matrix<float> matrix(impl_->data.data(), impl_->data.rows(), 128);
  impl_->index.reset(
      new cvflann::Index<cvflann::L2<float>>(matrix, cvflann::KDTreeIndexParams(options.num_trees)));
  const uint64_t seed = DeriveSeed(options.seed, stream);
  std::lock_guard<std::mutex> lock(FlannBuildMutex());
  std::srand(static_cast<unsigned int>(seed));
  cv::theRNG().state = seed;
  impl_->index->buildIndex();
}

FeatureIndex::~FeatureIndex() = default;

size_t FeatureIndex::size() const { return static_cast<size_t>(impl_->data.rows()); }
const FloatDescriptors& FeatureIndex::descriptors() const { return impl_->data; }
const Eigen::VectorXf& FeatureIndex::squared_norms() const { return impl_->norms; }
bool FeatureIndex::has_tree() const { return impl_->index != nullptr; }

void FeatureIndex::SearchTwoNearest(const FloatDescriptors& query, int num_checks, std::vector<int>* indices,
                                    std::vector<float>* squared_distances) const {
  PSFM_CHECK(size() >= 2);
  const size_t n = static_cast<size_t>(query.rows());
  if (impl_->index == nullptr) {
    TwoNearest nearest;
    ExactTwoNearest(query, SquaredRowNorms(query), impl_->data, impl_->norms, &nearest, nullptr);
    *indices = std::move(nearest.index);
    *squared_distances = std::move(nearest.d2);
    return;
  }
  indices->assign(2 * n, -1);
  squared_distances->assign(2 * n, 0.0f);
  if (n == 0) return;
  cvflann::Matrix<float> q(const_cast<float*>(query.data()), n, 128);
  cvflann::Matrix<int> idx(indices->data(), n, 2);
  cvflann::Matrix<float> dist(squared_distances->data(), n, 2);
  impl_->index->knnSearch(q, idx, dist, 2, cvflann::SearchParams(num_checks));
}

namespace {

// Best match for every query row (two nearest neighbours in `nearest`) passing the ratio and
// distance tests, or -1.
std::vector<int> RatioTested(const TwoNearest& nearest, const FeatureMatchingOptions& options) {
  // uint8 RootSIFT rows have norm 512: unit-norm distance = sqrt(d2) / 512.
  const double max_d2 = std::pow(options.max_distance * 512.0, 2);
  const double ratio2 = options.max_ratio * options.max_ratio;
  const std::vector<int>& idx = nearest.index;
  const std::vector<float>& d2 = nearest.d2;
  std::vector<int> best(idx.size() / 2, -1);
  for (size_t i = 0; i < best.size(); ++i) {
    const float best_d2 = d2[2 * i], second_d2 = d2[2 * i + 1];
    if (idx[2 * i] < 0 || best_d2 > max_d2) continue;
    if (idx[2 * i + 1] >= 0 && !(best_d2 < ratio2 * second_d2)) continue;
    best[i] = idx[2 * i];
  }
  return best;
}

TwoNearest SearchTwoNearest(const FeatureIndex& from, const FeatureIndex& to, const FeatureMatchingOptions& options) {
  TwoNearest nearest;
  to.SearchTwoNearest(from.descriptors(), options.num_checks, &nearest.index, &nearest.d2);
  return nearest;
}

}  // namespace

std::vector<FeatureMatch> MatchFeatures(const FeatureIndex& index1, const FeatureIndex& index2,
                                        const FeatureMatchingOptions& options) {
  options.Check();
  std::vector<FeatureMatch> matches;
  if (index1.size() < 2 || index2.size() < 2) return matches;
  TwoNearest nearest12, nearest21;
  if (index1.has_tree() || index2.has_tree()) {
    nearest12 = SearchTwoNearest(index1, index2, options);
    if (options.cross_check) nearest21 = SearchTwoNearest(index2, index1, options);
  } else {
    // One GEMM gives both directions.
    ExactTwoNearest(index1.descriptors(), index1.squared_norms(), index2.descriptors(), index2.squared_norms(),
                    &nearest12, options.cross_check ? &nearest21 : nullptr);
  }
  const std::vector<int> best12 = RatioTested(nearest12, options);
  std::vector<int> best21;
  if (options.cross_check) best21 = RatioTested(nearest21, options);
  for (size_t i = 0; i < best12.size(); ++i) {
    const int j = best12[i];
    if (j < 0) continue;
    if (options.cross_check && best21[j] != static_cast<int>(i)) continue;
    matches.push_back({static_cast<point2D_t>(i), static_cast<point2D_t>(j)});
  }
  return matches;
}

std::vector<FeatureMatch> MatchDescriptors(const Descriptors& descriptors1, const Descriptors& descriptors2,
                                           const FeatureMatchingOptions& options) {
  const FeatureIndex index1(descriptors1, options, 1), index2(descriptors2, options, 2);
  return MatchFeatures(index1, index2, options);
}

}  // namespace psfm
