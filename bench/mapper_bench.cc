// Full-size acceptance blocks of issue 4 (synthetic track-level, 0.5 px noise, 15% outlier
// matches): 250-image nadir and 750-image five-camera oblique. Each runs once and reports the
// registered ratio, camera-centre RMSE (m and GSD), mean reprojection error and phase times as
// benchmark counters.  Run: build/mapper_bench --benchmark_filter=Nadir (or Oblique).
#include <benchmark/benchmark.h>

#include "core/timer.h"
#include "mapper/incremental_mapper.h"
#include "synth/model_compare.h"
#include "synth/synthetic_block.h"

namespace psfm {
namespace {

void RunBlock(benchmark::State& state, RigType rig, int num_images) {
  SyntheticBlockOptions so;
  so.rig = rig;
  so.num_images = num_images;
  const SyntheticBlock block = GenerateSyntheticBlock(so);
  IncrementalMapperOptions o;
  o.num_threads = static_cast<int>(state.range(0));
  for (auto _ : state) {
    const MapperResult result = RunIncrementalMapper(block.input, o);
    state.PauseTiming();
    if (result.models.empty()) {
      state.SkipWithError("no model");
      break;
    }
    const ModelComparison c = CompareToGroundTruth(result.models[0], block.ground_truth, block.gsd_m);
    state.counters["images"] = static_cast<double>(block.input.images.size());
    state.counters["registered_ratio"] = c.registered_ratio;
    state.counters["models"] = static_cast<double>(result.models.size());
    state.counters["points"] = static_cast<double>(c.num_points3D);
    state.counters["center_rmse_m"] = c.center_error_rmse_m;
    state.counters["center_rmse_gsd"] = c.center_error_rmse_gsd;
    state.counters["reproj_px"] = c.mean_reprojection_error_px;
    state.counters["t_registration_s"] = result.stats.time_registration_s;
    state.counters["t_triangulation_s"] = result.stats.time_triangulation_s;
    state.counters["t_local_ba_s"] = result.stats.time_local_ba_s;
    state.counters["t_global_ba_s"] = result.stats.time_global_ba_s;
    state.counters["t_total_s"] = result.stats.time_total_s;
    state.counters["peak_mem_mb"] = PeakMemoryBytes() / 1e6;
    state.ResumeTiming();
  }
}

void BM_MapperNadir250(benchmark::State& state) { RunBlock(state, RigType::kNadir, 250); }
void BM_MapperOblique750(benchmark::State& state) { RunBlock(state, RigType::kOblique5, 750); }

BENCHMARK(BM_MapperNadir250)->Arg(2)->Iterations(1)->Unit(benchmark::kSecond);
BENCHMARK(BM_MapperOblique750)->Arg(2)->Iterations(1)->Unit(benchmark::kSecond);

}  // namespace
}  // namespace psfm

BENCHMARK_MAIN();
