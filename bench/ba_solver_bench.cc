// Global bundle adjustment of a saved model with each linear solver, to choose the BA solver
// for a block (the final BA of `psfm reconstruct` and the mapper's global BAs dominate their
// time on dense oblique blocks). Reads the model named by PSFM_BA_MODEL (a COLMAP sparse
// folder, e.g. <reconstruct output>/sparse); every run starts from the same perturbed copy
// (camera centres moved by 1e-3 of the extent of all centres, seeded) and
// runs 10 LM iterations (PSFM_BA_ITERATIONS=N: N), so the time per iteration of the solvers
// compares (BM_Jacobians: the same for automatic against analytic Jacobians).
// BM_ReferenceGlobalBa is the physical reference of a reconstruction's time: one global BA of
// the final model from that perturbed start with psfm's default BA options (the solver kAuto
// picks, default iteration cap and tolerances, i.e. the final BA of `psfm reconstruct` with
// fixed intrinsics), run to convergence; reconstruct's wall time divided by it is the multiple.
//   PSFM_BA_MODEL=/tmp/rb/oblique_750/parallel/sparse build/ba_solver_bench
//   PSFM_BA_MODEL=... build/ba_solver_bench --benchmark_filter=Reference
// (PSFM_BA_SOLVER=sparse|dense|iterative forces its solver, PSFM_BA_OUTPUT=DIR writes its result.)
// BM_ConvergedGlobalBa runs the same BA far past psfm's stopping rule (function tolerance 1e-10,
// 300 iterations) and, with PSFM_BA_OUTPUT=DIR, writes the result as a COLMAP model: with
// PSFM_BA_SIGMA=0 (no perturbation; default 1e-3) it tells whether a model is at its optimum
// (`psfm compare` the written model against the ground truth):
//   PSFM_BA_MODEL=OUT/sparse PSFM_BA_SIGMA=0 PSFM_BA_OUTPUT=/tmp/conv build/ba_solver_bench --benchmark_filter=Converged
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "ba/bundle_adjustment.h"
#include "parallel/merging.h"
#include "core/random.h"
#include "scene/colmap_io.h"

namespace psfm {
namespace {

const Reconstruction& Model() {
  static const Reconstruction model = [] {
    const char* dir = std::getenv("PSFM_BA_MODEL");
    if (!dir) return Reconstruction();
    Reconstruction rec = ReadColmapModel(dir);
    // Sigma: 1e-3 of the extent of the camera centres (rig cameras share centres, so the
    // distance between successive images is no scale).
    const std::vector<image_t> ids = RegisteredImageIds(rec);
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
    for (image_t id : ids) {
      const Eigen::Vector3d c = ProjectionCenter(rec.images.at(id).cam_from_world);
      lo = lo.cwiseMin(c);
      hi = hi.cwiseMax(c);
    }
    const char* relative = std::getenv("PSFM_BA_SIGMA");
    const double sigma = ids.empty() ? 0 : (relative ? std::atof(relative) : 1e-3) * (hi - lo).norm();
    Rng rng = MakeRng(1);
    std::normal_distribution<double> noise(0, sigma);
    for (image_t id : ids) {
      Rigid3d& pose = rec.images.at(id).cam_from_world;
      const Eigen::Vector3d center = ProjectionCenter(pose) + Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
      pose.translation = -(pose.rotation * center);
    }
    return rec;
  }();
  return model;
}

// LM iterations of the per-solver and Jacobian benchmarks: PSFM_BA_ITERATIONS, default 10.
int FixedIterations() {
  const char* n = std::getenv("PSFM_BA_ITERATIONS");
  return n && std::atoi(n) > 0 ? std::atoi(n) : 10;
}

// Times one global BA of a fresh copy of the model per iteration; returns the last summary and,
// with PSFM_BA_OUTPUT=DIR, writes the last adjusted model there.
BundleAdjustmentSummary TimeGlobalBa(benchmark::State& state, const BundleAdjustmentOptions& options) {
  BundleAdjustmentSummary summary;
  Reconstruction rec;
  for (auto _ : state) {
    state.PauseTiming();
    rec = Model();
    state.ResumeTiming();
    summary = GlobalBundleAdjust(options, &rec);
  }
  if (const char* out = std::getenv("PSFM_BA_OUTPUT")) WriteColmapModel(rec, out);
  return summary;
}

void RunSolver(benchmark::State& state, BASolver solver) {
  if (Model().images.empty()) {
    state.SkipWithError("set PSFM_BA_MODEL to a COLMAP sparse model folder");
    return;
  }
  BundleAdjustmentOptions options;
  options.ceres.solver = solver;
  options.max_iterations = FixedIterations();
  options.function_tolerance = 0;  // run all iterations: time per iteration is comparable
  options.parameter_tolerance = 0;
  options.num_threads = static_cast<int>(state.range(0));
  const BundleAdjustmentSummary summary = TimeGlobalBa(state, options);
  state.counters["images"] = static_cast<double>(NumRegisteredImages(Model()));
  state.counters["points"] = static_cast<double>(Model().points3D.size());
  state.counters["iterations"] = summary.num_iterations;
  const std::vector<image_t> ids = RegisteredImageIds(Model());
  state.counters["covisibility"] = CovisibilityDensity(Model(), std::set<image_t>(ids.begin(), ids.end()));
  state.counters["initial_rmse_px"] = summary.initial_rmse_px;
  state.counters["final_rmse_px"] = summary.final_rmse_px;
}

void BM_SparseSchur(benchmark::State& state) { RunSolver(state, BASolver::kSparseSchur); }

// 10 iterations of the solver kAuto picks with automatic (0) or analytic (1) Jacobians of the
// fixed-intrinsics residuals (CeresBundleAdjustmentOptions::analytic_jacobians), 2 threads.
void BM_Jacobians(benchmark::State& state) {
  if (Model().images.empty()) {
    state.SkipWithError("set PSFM_BA_MODEL to a COLMAP sparse model folder");
    return;
  }
  BundleAdjustmentOptions options;
  options.ceres.analytic_jacobians = state.range(0) == 1;
  options.max_iterations = FixedIterations();
  options.function_tolerance = 0;
  options.parameter_tolerance = 0;
  options.num_threads = 2;
  const BundleAdjustmentSummary summary = TimeGlobalBa(state, options);
  state.counters["ba_iterations"] = summary.num_iterations;
  state.counters["final_rmse_px"] = summary.final_rmse_px;
  state.SetLabel(std::string(state.range(0) ? "analytic " : "autodiff ") + summary.solver);
}
void BM_IterativeSchur(benchmark::State& state) { RunSolver(state, BASolver::kIterativeSchur); }
void BM_DenseSchur(benchmark::State& state) { RunSolver(state, BASolver::kDenseSchur); }

void BM_ReferenceGlobalBa(benchmark::State& state) {
  if (Model().images.empty()) {
    state.SkipWithError("set PSFM_BA_MODEL to a COLMAP sparse model folder");
    return;
  }
  BundleAdjustmentOptions options = FinalBundleAdjustmentDefaults();  // MergeOptions::ba
  options.num_threads = static_cast<int>(state.range(0));
  // PSFM_BA_SOLVER=sparse|dense|iterative overrides the solver psfm picks (to compare them on
  // a whole BA); PSFM_BA_OUTPUT=DIR writes the adjusted model (`psfm compare` it).
  if (const char* solver = std::getenv("PSFM_BA_SOLVER")) {
    const std::string name = solver;
    options.ceres.solver = name == "sparse" ? BASolver::kSparseSchur
                           : name == "dense" ? BASolver::kDenseSchur
                           : name == "iterative" ? BASolver::kIterativeSchur : BASolver::kAuto;
  }
  const BundleAdjustmentSummary summary = TimeGlobalBa(state, options);
  state.counters["images"] = static_cast<double>(NumRegisteredImages(Model()));
  state.counters["ba_iterations"] = summary.num_iterations;
  state.counters["initial_rmse_px"] = summary.initial_rmse_px;
  state.counters["final_rmse_px"] = summary.final_rmse_px;
  state.counters["ba_time_s"] = summary.time_s;
  state.SetLabel(summary.solver);
}

void BM_ConvergedGlobalBa(benchmark::State& state) {
  if (Model().images.empty()) {
    state.SkipWithError("set PSFM_BA_MODEL to a COLMAP sparse model folder");
    return;
  }
  BundleAdjustmentOptions options = FinalBundleAdjustmentDefaults();
  options.function_tolerance = 1e-10;
  options.parameter_tolerance = 1e-12;
  options.max_iterations = 300;
  options.num_threads = static_cast<int>(state.range(0));
  const BundleAdjustmentSummary summary = TimeGlobalBa(state, options);
  state.counters["ba_iterations"] = summary.num_iterations;
  state.counters["initial_rmse_px"] = summary.initial_rmse_px;
  state.counters["final_rmse_px"] = summary.final_rmse_px;
  state.SetLabel(summary.solver);
}

BENCHMARK(BM_ReferenceGlobalBa)->Arg(2)->Iterations(1)->Unit(benchmark::kSecond);
BENCHMARK(BM_ConvergedGlobalBa)->Arg(2)->Iterations(1)->Unit(benchmark::kSecond);
BENCHMARK(BM_Jacobians)->Arg(0)->Arg(1)->Iterations(1)->Unit(benchmark::kSecond);
BENCHMARK(BM_SparseSchur)->Arg(1)->Arg(2)->Iterations(1)->Unit(benchmark::kSecond);
BENCHMARK(BM_IterativeSchur)->Arg(1)->Arg(2)->Iterations(1)->Unit(benchmark::kSecond);
BENCHMARK(BM_DenseSchur)->Arg(1)->Arg(2)->Iterations(1)->Unit(benchmark::kSecond);

}  // namespace
}  // namespace psfm

BENCHMARK_MAIN();
