// Nearest-neighbour engines for putative matching on real descriptors: time per pair and recall
// against exact matching (issue 14). Reads two images' RootSIFT uint8 descriptors from a psfm or
// COLMAP database (both store them the same way):
//
//   PSFM_BENCH_DB=work/psfm.db [PSFM_BENCH_PAIR=1,2] build/matcher_engines_bench
//
// Engines: psfm's exact kernel (BM_ExactGemm: the best this CPU has, AVX-512 VNNI uint8 x int8
// or AVX2 int16 products fused with the two-nearest bookkeeping; BM_ExactInt16Avx2: the AVX2
// kernel forced; BM_ExactFloatGemm: the portable OpenBLAS float fallback; all the same result), FLANN,
// hnswlib and, when built with libfaiss-dev (tools/install-deps.sh --bench), FAISS's brute force
// (IndexFlatL2: BLAS sgemm + heap) and HNSW.
//
// Each benchmark is one pair matched both ways (ratio 0.8, mutual check), the per-image index
// already built (psfm builds it once per image and reuses it over all the image's pairs;
// "build_ms" is that one-off cost per image). Counters: recall = fraction of the exact engine's
// final matches also found; nn_recall = fraction of queries whose nearest neighbour is the exact
// one. Run single-threaded (psfm runs one pair per thread).
#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdlib>
#include <memory>
#include <set>
#include <sstream>

#include <hnswlib/hnswlib.h>
#ifdef PSFM_HAVE_FAISS
#include <faiss/IndexFlat.h>
#include <faiss/IndexHNSW.h>
#include <omp.h>
#endif

#include "features/database.h"
#include "features/matcher.h"

namespace psfm {
namespace {

struct Data {
  Descriptors d1, d2;
  FloatDescriptors f1, f2;
  std::vector<FeatureMatch> exact;  // mutual ratio-tested matches of the exact engine
  TwoNearest nn12, nn21;            // exact nearest neighbours
  std::string error;
};

const Data& GetData() {
  static const Data data = [] {
    Data d;
    const char* path = std::getenv("PSFM_BENCH_DB");
    if (path == nullptr) {
      d.error = "set PSFM_BENCH_DB to a database with features";
      return d;
    }
    image_t a = 1, b = 2;
    if (const char* pair = std::getenv("PSFM_BENCH_PAIR")) {
      char comma;
      std::istringstream(pair) >> a >> comma >> b;
    }
    const Database db(path, true);
    d.d1 = db.ReadDescriptors(a);
    d.d2 = db.ReadDescriptors(b);
    d.f1 = d.d1.cast<float>();
    d.f2 = d.d2.cast<float>();
    d.exact = MatchDescriptors(d.d1, d.d2, FeatureMatchingOptions());
    ExactTwoNearest(d.f1, SquaredRowNorms(d.f1), d.f2, SquaredRowNorms(d.f2), &d.nn12, &d.nn21);
    return d;
  }();
  return data;
}

// Mutual ratio test on two-nearest results (same rule as MatchFeatures).
std::vector<FeatureMatch> Mutual(const TwoNearest& n12, const TwoNearest& n21) {
  const FeatureMatchingOptions o;
  const float max_d2 = static_cast<float>(std::pow(o.max_distance * 512, 2)), r2 = o.max_ratio * o.max_ratio;
  auto best = [&](const TwoNearest& n, size_t i) {
    if (n.index[2 * i] < 0 || n.d2[2 * i] > max_d2) return -1;
    if (n.index[2 * i + 1] >= 0 && !(n.d2[2 * i] < r2 * n.d2[2 * i + 1])) return -1;
    return n.index[2 * i];
  };
  std::vector<FeatureMatch> matches;
  for (size_t i = 0; i < n12.index.size() / 2; ++i) {
    const int j = best(n12, i);
    if (j >= 0 && best(n21, static_cast<size_t>(j)) == static_cast<int>(i))
      matches.push_back({static_cast<point2D_t>(i), static_cast<point2D_t>(j)});
  }
  return matches;
}

void SetCounters(benchmark::State& state, const std::vector<FeatureMatch>& matches, const TwoNearest& n12,
                 double build_ms) {
  const Data& d = GetData();
  const std::set<std::pair<point2D_t, point2D_t>> got = [&] {
    std::set<std::pair<point2D_t, point2D_t>> s;
    for (const FeatureMatch& m : matches) s.emplace(m.idx1, m.idx2);
    return s;
  }();
  size_t found = 0, nn = 0;
  for (const FeatureMatch& m : d.exact) found += got.count({m.idx1, m.idx2});
  for (size_t i = 0; i < n12.index.size() / 2; ++i) nn += n12.index[2 * i] == d.nn12.index[2 * i];
  state.counters["recall"] = d.exact.empty() ? 1.0 : static_cast<double>(found) / d.exact.size();
  state.counters["nn_recall"] = static_cast<double>(nn) / (n12.index.size() / 2);
  state.counters["matches"] = static_cast<double>(matches.size());
  state.counters["exact_matches"] = static_cast<double>(d.exact.size());
  state.counters["features"] = static_cast<double>(d.d1.rows());
  state.counters["build_ms"] = build_ms;
}

double Ms(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

void BM_ExactGemm(benchmark::State& state) {
  const Data& d = GetData();
  if (!d.error.empty()) return state.SkipWithError(d.error.c_str());
  FeatureMatchingOptions o;
  auto t0 = std::chrono::steady_clock::now();
  const FeatureIndex i1(d.d1, o, 1), i2(d.d2, o, 2);
  const double build_ms = Ms(t0) / 2;
  std::vector<FeatureMatch> matches;
  for (auto _ : state) matches = MatchFeatures(i1, i2, o);
  SetCounters(state, matches, d.nn12, build_ms);
}
BENCHMARK(BM_ExactGemm)->Unit(benchmark::kMillisecond)->UseRealTime();

// One exact kernel, forced: the int16 AVX2 kernel (what runs where the CPU has AVX2 but not
// AVX-512 VNNI) or the portable fallback (OpenBLAS float GEMM + scalar bookkeeping, no AVX2).
void RunForcedKernel(benchmark::State& state, bool integer_kernel) {
  const Data& d = GetData();
  if (!d.error.empty()) return state.SkipWithError(d.error.c_str());
  const Eigen::VectorXf n1 = SquaredRowNorms(d.f1), n2 = SquaredRowNorms(d.f2);
  TwoNearest n12, n21;
  std::vector<FeatureMatch> matches;
  for (auto _ : state) {
    ExactTwoNearest(d.f1, n1, d.f2, n2, &n12, &n21, 256, integer_kernel, false);
    matches = Mutual(n12, n21);
  }
  SetCounters(state, matches, n12, 0.0);
}
void BM_ExactInt16Avx2(benchmark::State& state) { RunForcedKernel(state, true); }
BENCHMARK(BM_ExactInt16Avx2)->Unit(benchmark::kMillisecond)->UseRealTime();
void BM_ExactFloatGemm(benchmark::State& state) { RunForcedKernel(state, false); }
BENCHMARK(BM_ExactFloatGemm)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Flann(benchmark::State& state) {
  const Data& d = GetData();
  if (!d.error.empty()) return state.SkipWithError(d.error.c_str());
  FeatureMatchingOptions o;
  o.engine = MatcherEngine::kFlann;
  o.num_trees = static_cast<int>(state.range(0));
  o.num_checks = static_cast<int>(state.range(1));
  auto t0 = std::chrono::steady_clock::now();
  const FeatureIndex i1(d.d1, o, 1), i2(d.d2, o, 2);
  const double build_ms = Ms(t0) / 2;
  std::vector<FeatureMatch> matches;
  for (auto _ : state) matches = MatchFeatures(i1, i2, o);
  TwoNearest n12;
  i2.SearchTwoNearest(i1.descriptors(), o.num_checks, &n12.index, &n12.d2);
  SetCounters(state, matches, n12, build_ms);
}
BENCHMARK(BM_Flann)->Args({4, 128})->Args({4, 64})->Args({4, 32})->Args({8, 256})
    ->ArgNames({"trees", "checks"})->Unit(benchmark::kMillisecond)->UseRealTime();

// hnswlib (header-only), one graph per image, searched with ef = range(1).
std::unique_ptr<hnswlib::HierarchicalNSW<float>> BuildHnsw(hnswlib::L2Space* space, const FloatDescriptors& f, int m) {
  auto index = std::make_unique<hnswlib::HierarchicalNSW<float>>(space, f.rows(), m, 100, 7);
  for (Eigen::Index i = 0; i < f.rows(); ++i) index->addPoint(f.row(i).data(), static_cast<size_t>(i));
  return index;
}

TwoNearest SearchHnsw(const hnswlib::HierarchicalNSW<float>& index, const FloatDescriptors& q) {
  TwoNearest n;
  n.index.assign(2 * q.rows(), -1);
  n.d2.assign(2 * q.rows(), 0);
  for (Eigen::Index i = 0; i < q.rows(); ++i) {
    auto top = index.searchKnn(q.row(i).data(), 2);  // max-heap: farthest first
    for (int k = static_cast<int>(top.size()) - 1; k >= 0; --k, top.pop()) {
      n.index[2 * i + k] = static_cast<int>(top.top().second);
      n.d2[2 * i + k] = top.top().first;
    }
  }
  return n;
}

void BM_Hnswlib(benchmark::State& state) {
  const Data& d = GetData();
  if (!d.error.empty()) return state.SkipWithError(d.error.c_str());
  hnswlib::L2Space space(128);
  auto t0 = std::chrono::steady_clock::now();
  auto h1 = BuildHnsw(&space, d.f1, static_cast<int>(state.range(0)));
  auto h2 = BuildHnsw(&space, d.f2, static_cast<int>(state.range(0)));
  const double build_ms = Ms(t0) / 2;
  h1->setEf(static_cast<size_t>(state.range(1)));
  h2->setEf(static_cast<size_t>(state.range(1)));
  TwoNearest n12, n21;
  std::vector<FeatureMatch> matches;
  for (auto _ : state) {
    n12 = SearchHnsw(*h2, d.f1);
    n21 = SearchHnsw(*h1, d.f2);
    matches = Mutual(n12, n21);
  }
  SetCounters(state, matches, n12, build_ms);
}
BENCHMARK(BM_Hnswlib)->Args({16, 32})->Args({16, 64})->Args({32, 128})
    ->ArgNames({"M", "ef"})->Unit(benchmark::kMillisecond)->UseRealTime();

#ifdef PSFM_HAVE_FAISS
// FAISS k = 2 search of every row of q in index (one OpenMP thread: psfm runs one pair per thread).
TwoNearest SearchFaiss(const faiss::Index& index, const FloatDescriptors& q) {
  std::vector<float> distances(2 * q.rows());
  std::vector<faiss::Index::idx_t> labels(2 * q.rows());
  index.search(q.rows(), q.data(), 2, distances.data(), labels.data());
  TwoNearest n;
  n.index.assign(labels.begin(), labels.end());
  n.d2 = std::move(distances);
  for (size_t k = 0; k < n.index.size(); ++k)
    if (n.index[k] < 0) n.d2[k] = 0;
  return n;
}

// Brute force: IndexFlatL2 (exact up to float rounding of |a|^2 + |b|^2 - 2 a.b).
// The timed loop of the FAISS engines: both directions' two nearest neighbours, mutual matches.
void TimeFaissPair(benchmark::State& state, const Data& d, const faiss::Index& i1, const faiss::Index& i2,
                   double build_ms) {
  TwoNearest n12, n21;
  std::vector<FeatureMatch> matches;
  for (auto _ : state) {
    n12 = SearchFaiss(i2, d.f1);
    n21 = SearchFaiss(i1, d.f2);
    matches = Mutual(n12, n21);
  }
  SetCounters(state, matches, n12, build_ms);
}

void BM_FaissFlat(benchmark::State& state) {
  const Data& d = GetData();
  if (!d.error.empty()) return state.SkipWithError(d.error.c_str());
  omp_set_num_threads(1);
  auto t0 = std::chrono::steady_clock::now();
  faiss::IndexFlatL2 i1(128), i2(128);
  i1.add(d.f1.rows(), d.f1.data());
  i2.add(d.f2.rows(), d.f2.data());
  const double build_ms = Ms(t0) / 2;
  TimeFaissPair(state, d, i1, i2, build_ms);
}
BENCHMARK(BM_FaissFlat)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_FaissHnsw(benchmark::State& state) {
  const Data& d = GetData();
  if (!d.error.empty()) return state.SkipWithError(d.error.c_str());
  omp_set_num_threads(1);
  auto t0 = std::chrono::steady_clock::now();
  faiss::IndexHNSWFlat i1(128, static_cast<int>(state.range(0))), i2(128, static_cast<int>(state.range(0)));
  i1.add(d.f1.rows(), d.f1.data());
  i2.add(d.f2.rows(), d.f2.data());
  const double build_ms = Ms(t0) / 2;
  i1.hnsw.efSearch = i2.hnsw.efSearch = static_cast<int>(state.range(1));
  TimeFaissPair(state, d, i1, i2, build_ms);
}
BENCHMARK(BM_FaissHnsw)->Args({32, 64})->Args({32, 128})->ArgNames({"M", "ef"})->Unit(benchmark::kMillisecond)
    ->UseRealTime();
#endif

}  // namespace
}  // namespace psfm

BENCHMARK_MAIN();
