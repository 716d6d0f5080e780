// Issue 5 micro-benchmark, the paper's Fig. 10 comparison: common 3D points of a 40-image cluster with a reference
// model via the on-demand correspondence graph (matches read per query from the database)
// versus the all-at-once graph (every match of the block in memory); counters report the
// matches held in memory and the process peak RSS.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <string>

#include "core/timer.h"
#include "features/database.h"
#include "parallel/common_points.h"
#include "synth/synthetic_block.h"

namespace fs = std::filesystem;
using namespace psfm;

namespace {

// A block in a temp database; the reference model = all but the last 40 images of the ground
// truth (tracks restricted), the source = those 40.
struct Fixture {
  std::string dir;
  SyntheticBlock block;
  Reconstruction reference, source;
  Fixture() {
    dir = (fs::temp_directory_path() / "psfm_merge_bench").string();
    fs::create_directories(dir);
    SyntheticBlockOptions options;
    options.num_images = 300;
    options.points_per_image = 1000;
    block = GenerateSyntheticBlock(options);
    fs::remove(dir + "/db.sqlite");
    Database database(dir + "/db.sqlite");
    WriteSyntheticBlockToDatabase(block, &database);
    std::vector<image_t> ids;
    for (const auto& kv : block.ground_truth.images) ids.push_back(kv.first);
    source = Restrict(std::vector<image_t>(ids.end() - 40, ids.end()));
    reference = Restrict(std::vector<image_t>(ids.begin(), ids.end() - 40));
  }
  Reconstruction Restrict(const std::vector<image_t>& ids) const {
    Reconstruction sub;
    sub.cameras = block.ground_truth.cameras;
    for (image_t id : ids) {
      Image image = block.ground_truth.images.at(id);
      for (Point2D& p : image.points2D) p.point3D_id = kInvalidPoint3DId;
      sub.images[id] = image;
    }
    for (const auto& [pid, point] : block.ground_truth.points3D) {
      std::vector<TrackElement> track;
      for (const auto& el : point.track)
        if (sub.images.count(el.image_id)) track.push_back(el);
      if (track.size() >= 2) AddPoint3D(&sub, point.xyz, track);
    }
    return sub;
  }
};

Fixture& GetFixture() {
  static Fixture fixture;
  return fixture;
}

void BM_CommonPointsOnDemand(benchmark::State& state) {
  Fixture& f = GetFixture();
  Database database(f.dir + "/db.sqlite", true);
  size_t n = 0, loaded = 0;
  for (auto _ : state) {
    const DatabaseMatchSource source(&database);
    CommonPointsStats stats;
    n = FindCommonPoints(source, f.source, f.reference, &stats).size();
    loaded = stats.num_matches_loaded;
  }
  state.counters["common_points"] = n;
  state.counters["matches_in_memory"] = loaded;
  state.counters["peak_rss_mb"] = PeakMemoryBytes() / 1048576.0;
}

void BM_CommonPointsAllAtOnce(benchmark::State& state) {
  Fixture& f = GetFixture();
  Database database(f.dir + "/db.sqlite", true);
  size_t n = 0, resident = 0;
  for (auto _ : state) {
    const InMemoryMatchSource source(LoadMapperInput(database, {}, 15));  // the whole correspondence graph
    n = FindCommonPoints(source, f.source, f.reference).size();
    resident = source.NumResidentMatches();
  }
  state.counters["common_points"] = n;
  state.counters["matches_in_memory"] = resident;
  state.counters["peak_rss_mb"] = PeakMemoryBytes() / 1048576.0;
}

BENCHMARK(BM_CommonPointsOnDemand)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CommonPointsAllAtOnce)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
