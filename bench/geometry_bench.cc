// Micro-benchmarks of the geometry kernels on synthetic correspondences (0.5 px noise,
// `outlier %` random matches, f = 3000 px, 2 px threshold).
#include <benchmark/benchmark.h>

#include "core/random.h"
#include "geometry/absolute_pose.h"
#include "geometry/relative_pose.h"
#include "geometry/triangulation.h"
#include "geometry/two_view.h"

namespace psfm {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kFocalPx = 3000;

struct Scene {
  Camera camera = Camera::Pinhole(1, 4000, 3000, kFocalPx, kFocalPx, 2000, 1500);
  Rigid3d cam2_from_cam1;
  std::vector<Eigen::Vector3d> points;  // cam1 frame
  std::vector<Eigen::Vector2d> pixels1, pixels2;
  std::vector<Eigen::Vector3d> bearings1, bearings2;
};

Scene MakeScene(int n, double outlier_ratio, uint64_t seed) {
  Rng rng = MakeRng(seed);
  std::uniform_real_distribution<double> u(0.05, 0.95), depth(8, 12), any(0, 1);
  std::normal_distribution<double> noise(0, 0.5);
  Scene s;
  s.cam2_from_cam1.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(5 * kPi / 180, Eigen::Vector3d(0.3, 1, 0.1).normalized()));
  s.cam2_from_cam1.translation = Eigen::Vector3d(1.5, 0.3, 0.2);
  while (static_cast<int>(s.points.size()) < n) {
    const Eigen::Vector2d px(u(rng) * 4000, u(rng) * 3000);
    const Eigen::Vector3d X = Eigen::Vector3d(ImageToNormalized(s.camera, px).homogeneous()) * depth(rng);
    Eigen::Vector2d px2;
    if (!ProjectToImage(s.camera, s.cam2_from_cam1 * X, &px2)) continue;
    Eigen::Vector2d px1 = px + Eigen::Vector2d(noise(rng), noise(rng));
    px2 += Eigen::Vector2d(noise(rng), noise(rng));
    if (any(rng) < outlier_ratio) px2 = Eigen::Vector2d(any(rng) * 4000, any(rng) * 3000);
    s.points.push_back(X);
    s.pixels1.push_back(px1);
    s.pixels2.push_back(px2);
    s.bearings1.push_back(ImageToBearing(s.camera, px1));
    s.bearings2.push_back(ImageToBearing(s.camera, px2));
  }
  return s;
}

RansacOptions Options() {
  RansacOptions o;
  o.max_error = 2.0 / kFocalPx;
  return o;
}

void BM_RelativePose(benchmark::State& state) {
  const Scene s = MakeScene(static_cast<int>(state.range(0)), state.range(1) / 100.0, 1);
  for (auto _ : state) benchmark::DoNotOptimize(EstimateRelativePose(s.bearings1, s.bearings2, Options()));
}
BENCHMARK(BM_RelativePose)->Args({200, 30})->Args({1000, 30})->Args({1000, 50})->Unit(benchmark::kMillisecond);

void BM_AbsolutePose(benchmark::State& state) {
  const Scene s = MakeScene(static_cast<int>(state.range(0)), state.range(1) / 100.0, 2);
  // Bearings of view 2 against the points of view 1 moved into cam2's frame is a resection of
  // cam2 with world = cam1.
  for (auto _ : state) benchmark::DoNotOptimize(EstimateAbsolutePose(s.bearings2, s.points, Options()));
}
BENCHMARK(BM_AbsolutePose)->Args({200, 30})->Args({1000, 30})->Args({1000, 50})->Unit(benchmark::kMillisecond);

void BM_VerifyTwoView(benchmark::State& state) {
  const Scene s = MakeScene(static_cast<int>(state.range(0)), state.range(1) / 100.0, 3);
  TwoViewOptions options;
  for (auto _ : state) benchmark::DoNotOptimize(VerifyTwoView(s.camera, s.camera, s.pixels1, s.pixels2, options));
}
BENCHMARK(BM_VerifyTwoView)->Args({1000, 30})->Unit(benchmark::kMillisecond);

void BM_TriangulateTwoView(benchmark::State& state) {
  const Scene s = MakeScene(1000, 0.0, 4);
  const std::vector<Rigid3d> poses = {Rigid3d(), s.cam2_from_cam1};
  TriangulationOptions options;
  size_t i = 0;
  for (auto _ : state) {
    const Eigen::Vector2d a = (s.bearings1[i].hnormalized()), b = (s.bearings2[i].hnormalized());
    benchmark::DoNotOptimize(TriangulatePoint(poses, {a, b}, options));
    i = (i + 1) % s.points.size();
  }
}
BENCHMARK(BM_TriangulateTwoView)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace psfm

BENCHMARK_MAIN();
