#include "parallel/track_completion.h"

#include <algorithm>
#include <iterator>

#include "core/check.h"
#include "core/timer.h"
#include "mapper/mapper_state.h"
#include "mapper/triangulator.h"
#include "scene/correspondence_graph.h"

namespace psfm {
namespace {

bool ShareModel(const std::map<image_t, std::set<int>>& models_of, image_t a, image_t b) {
  auto ia = models_of.find(a), ib = models_of.find(b);
  if (ia == models_of.end() || ib == models_of.end()) return false;
  for (int m : ia->second)
    if (ib->second.count(m)) return true;
  return false;
}

// The registered images of rec (keypoints = their points2D positions, cameras = rec's current
// intrinsics) and the selected pairs among them.
MapperInput CompletionInput(const MatchSource& matches, const std::map<image_t, std::set<int>>& models_of,
                            const TrackCompletionOptions& options, const Reconstruction& rec) {
  MapperInput input;
  input.cameras = rec.cameras;
  const std::vector<image_t> ids = RegisteredImageIds(rec);
  for (image_t id : ids) {
    const Image& image = rec.images.at(id);
    MapperImage& mi = input.images[id];
    mi.image_id = id;
    mi.camera_id = image.camera_id;
    mi.name = image.name;
    mi.keypoints.reserve(image.points2D.size());
    for (const Point2D& p : image.points2D) mi.keypoints.push_back(p.xy);
  }
  PairFilter keep;
  if (options.cross_model_pairs_only) keep = [&](image_t a, image_t b) { return !ShareModel(models_of, a, b); };
  for (auto& [pair_id, pair_matches] : matches.MatchesBetween(ids, ids, keep)) {
    const auto [id1, id2] = PairIdToImages(pair_id);
    input.pairs.push_back({id1, id2, std::move(pair_matches)});
  }
  return input;
}

std::set<point3D_t> AllPointIds(const Reconstruction& rec) {
  const std::vector<point3D_t> ids = SortedPointIds(rec);
  return {ids.begin(), ids.end()};
}

void Add(const TriangulationReport& r, TrackCompletionReport* report) {
  report->num_merged += r.num_merged;
  report->num_continued += r.num_continued;
  report->num_created += r.num_created;
}

}  // namespace

TrackCompletionReport CompleteCrossModelTracks(const MatchSource& matches,
                                               const std::map<image_t, std::set<int>>& models_of,
                                               const TrackCompletionOptions& options,
                                               const IncrementalMapperOptions& mapper, Reconstruction* rec) {
  PSFM_CHECK(rec != nullptr);
  Timer timer;
  TrackCompletionReport report;
  report.num_points_before = report.num_points_after = rec->points3D.size();
  if (!options.enabled || NumRegisteredImages(*rec) < 2) return report;
  const MapperInput input = CompletionInput(matches, models_of, options, *rec);
  report.num_pairs = input.pairs.size();
  for (const MapperPair& p : input.pairs) report.num_matches += p.matches.size();
  if (input.pairs.empty()) return report;
  const CorrespondenceGraph graph(input);
  const std::vector<Eigen::Vector2d> normalized = ComputeNormalizedFeatures(input, graph, mapper.num_threads);
  MapperState state = MakeMapperStateFromModel(input, graph, std::move(*rec), normalized);
  Add(CompleteAndMergeTracks(AllPointIds(state.rec), mapper, &state), &report);
  Add(RetriangulateAll(mapper, &state), &report);
  Add(CompleteAndMergeTracks(AllPointIds(state.rec), mapper, &state), &report);
  *rec = std::move(state.rec);
  report.num_points_after = rec->points3D.size();
  report.time_s = timer.ElapsedSeconds();
  return report;
}

}  // namespace psfm
