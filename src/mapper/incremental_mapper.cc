// The incremental SfM driver (paper section III-A): one function per stage, each in its own
// file (initial_pair, registration, triangulator, point_filter, bundle_adjustment); this file
// only schedules them. See docs/mapper.md.
#include "mapper/incremental_mapper.h"

#include <algorithm>
#include <set>

#include "core/check.h"
#include "core/timer.h"
#include "mapper/initial_pair.h"
#include "mapper/mapper_state.h"
#include "mapper/point_filter.h"
#include "mapper/registration.h"
#include "mapper/triangulator.h"
#include "scene/correspondence_graph.h"

namespace psfm {

namespace {

BundleAdjustmentOptions GlobalBAOptions(const IncrementalMapperOptions& o) {
  BundleAdjustmentOptions ba = o.ba;
  ba.num_threads = o.num_threads;
  ba.refine_intrinsics = false;  // only SelfCalibratingGlobalBA refines them
  return ba;
}

// A global BA while the model grows: stopped earlier than the model's last ones (issue 18).
BundleAdjustmentOptions IntermediateBAOptions(const IncrementalMapperOptions& o) {
  BundleAdjustmentOptions ba = GlobalBAOptions(o);
  ba.max_iterations = o.intermediate_ba_max_iterations;
  ba.function_tolerance = o.intermediate_ba_function_tolerance;
  return ba;
}

// Global BA that refines the intrinsics by the self-calibration rules; the normalized feature
// coordinates of the cameras it changed are recomputed so registration and triangulation use
// the new intrinsics.
int SelfCalibratingGlobalBA(const IncrementalMapperOptions& options, bool intermediate, MapperState* s) {
  std::set<camera_t> changed;
  const BundleAdjustmentSummary summary = SelfCalibratingBundleAdjust(
      intermediate ? IntermediateBAOptions(options) : GlobalBAOptions(options), options.self_calibration, s->input->cameras, &s->frozen_cameras, &s->rec, &changed,
      &s->principal_point);
  UpdateNormalizedFeatures(changed, options.num_threads, s);
  return summary.num_iterations;
}

BundleAdjustmentOptions LocalBAOptions(const IncrementalMapperOptions& o) {
  BundleAdjustmentOptions ba = GlobalBAOptions(o);
  ba.max_iterations = o.local_ba_max_iterations;
  ba.function_tolerance = o.local_ba_function_tolerance;
  return ba;
}

// Deletes every point and unregisters every image (a failed initial pair).
void ResetModel(MapperState* s) {
  std::vector<point3D_t> ids;
  for (const auto& kv : s->rec.points3D) ids.push_back(kv.first);
  for (point3D_t id : ids) DeletePoint(s, id);
  for (image_t id : RegisteredImageIds(s->rec)) DeregisterImage(s, id);
}

// Global BA, filtering, re-triangulation and track completion/merging over the whole model.
void GlobalRefinement(const IncrementalMapperOptions& options, bool intermediate, MapperState* s,
                      MapperStats* stats) {
  Timer timer;
  stats->num_global_ba_iterations += SelfCalibratingGlobalBA(options, intermediate, s);
  ++stats->num_global_ba;
  stats->num_points_filtered += FilterAllPoints(options, s);
  stats->time_global_ba_s += timer.ElapsedSeconds();
  timer.Restart();
  RetriangulateAll(options, s);
  std::set<point3D_t> all;
  for (const auto& kv : s->rec.points3D) all.insert(kv.first);
  stats->num_points_merged += CompleteAndMergeTracks(all, options, s).num_merged;
  stats->time_triangulation_s += timer.ElapsedSeconds();
}

// Tries initial-pair candidates in order until one yields a model.
bool InitializeModel(const IncrementalMapperOptions& options, std::set<std::pair<image_t, image_t>>* tried,
                     MapperState* s, MapperStats* stats) {
  for (const auto& [a, b] : RankInitialPairs(*s, options, *tried)) {
    tried->insert({a, b});
    ++stats->num_initial_pair_trials;
    Timer timer;
    const bool ok = TryInitialPair(a, b, options, s);
    stats->time_registration_s += timer.ElapsedSeconds();
    if (!ok) continue;
    timer.Restart();
    stats->num_global_ba_iterations += GlobalBundleAdjust(GlobalBAOptions(options), &s->rec).num_iterations;
    ++stats->num_global_ba;
    stats->num_points_filtered += FilterAllPoints(options, s);
    stats->time_global_ba_s += timer.ElapsedSeconds();
    if (static_cast<int>(s->rec.points3D.size()) >= options.init_min_num_inliers / 2) return true;
    ResetModel(s);
  }
  return false;
}

// The registered images sharing most 3D points with `image_id` (at most n - 1), plus itself.
std::set<image_t> LocalWindow(image_t image_id, int n, const MapperState& s) {
  std::map<image_t, int> shared;
  for (const Point2D& p : s.rec.images.at(image_id).points2D) {
    if (!p.HasPoint3D()) continue;
    for (const TrackElement& el : s.rec.points3D.at(p.point3D_id).track)
      if (el.image_id != image_id) ++shared[el.image_id];
  }
  std::vector<std::pair<int, image_t>> ranked;
  for (const auto& [id, count] : shared) ranked.emplace_back(-count, id);
  std::sort(ranked.begin(), ranked.end());
  std::set<image_t> window = {image_id};
  for (size_t k = 0; k < ranked.size() && static_cast<int>(window.size()) < n; ++k) window.insert(ranked[k].second);
  return window;
}

// Local BA around the new image (unless options.local_ba is off), then completion/merging and
// filtering of the points of its window.
void LocalRefinement(image_t image_id, const IncrementalMapperOptions& options, MapperState* s, MapperStats* stats) {
  Timer timer;
  BundleAdjustmentConfig config;
  config.variable_images = LocalWindow(image_id, options.local_ba_num_images, *s);
  config.points_of_variable_images_only = true;
  if (options.local_ba) {
    stats->num_local_ba_iterations += MakeBundleAdjuster(LocalBAOptions(options))->Solve(config, &s->rec).num_iterations;
    ++stats->num_local_ba;
  }
  std::set<point3D_t> changed;
  for (image_t id : config.variable_images)
    for (const Point2D& p : s->rec.images.at(id).points2D)
      if (p.HasPoint3D()) changed.insert(p.point3D_id);
  stats->time_local_ba_s += timer.ElapsedSeconds();
  timer.Restart();
  stats->num_points_merged += CompleteAndMergeTracks(changed, options, s).num_merged;
  stats->time_triangulation_s += timer.ElapsedSeconds();
  timer.Restart();
  stats->num_points_filtered += FilterPoints(changed, options, s);
  stats->time_local_ba_s += timer.ElapsedSeconds();
}

// Registers next-best images until none can be registered.
void GrowModel(const IncrementalMapperOptions& options, const ProgressCallback& progress, size_t num_done_before,
               MapperState* s, MapperStats* stats, std::map<image_t, std::string>* failures) {
  size_t num_at_last_global = s->num_registered;
  const size_t total = s->graph->ImageIds().size();
  while (true) {
    Timer timer;
    image_t added = kInvalidImageId;
    for (image_t id : RankNextImages(*s, options)) {
      const RegistrationReport r = RegisterNextImage(id, options, s);
      if (r.success) {
        added = id;
        break;
      }
      ++stats->num_registration_failures;
      (*failures)[id] = r.reason;
    }
    stats->time_registration_s += timer.ElapsedSeconds();
    if (added == kInvalidImageId) break;
    failures->erase(added);
    timer.Restart();
    TriangulateImage(added, options, s);
    stats->time_triangulation_s += timer.ElapsedSeconds();
    LocalRefinement(added, options, s, stats);
    if (s->num_registered >= (1.0 + options.global_ba_growth) * num_at_last_global &&
        s->num_registered >= num_at_last_global + options.global_ba_min_interval) {
      GlobalRefinement(options, /*intermediate=*/true, s, stats);
      num_at_last_global = s->num_registered;
    }
    ReportProgress(progress, "map", num_done_before + s->num_registered, total);
  }
}

// The model as output: registered images only, reprojection errors updated.
Reconstruction ExtractModel(const MapperState& s) {
  Reconstruction model = s.rec;
  for (auto it = model.images.begin(); it != model.images.end();) {
    it = it->second.registered ? std::next(it) : model.images.erase(it);
  }
  UpdateReprojectionErrors(&model);
  return model;
}

}  // namespace

MapperResult RunIncrementalMapper(const MapperInput& input, const IncrementalMapperOptions& options,
                                  const ProgressCallback& progress) {
  options.Check();
  Timer total_timer;
  MapperResult result;
  MapperStats& stats = result.stats;
  const CorrespondenceGraph graph(input, options.min_num_matches);
  const std::vector<Eigen::Vector2d> normalized = ComputeNormalizedFeatures(input, graph, options.num_threads);
  const std::vector<image_t>& ids = graph.ImageIds();
  std::vector<char> used(ids.size(), 0);
  std::set<std::pair<image_t, image_t>> tried;
  std::map<image_t, std::string> failures;
  std::map<image_t, std::string> discarded;
  size_t num_done = 0;
  while (true) {
    MapperState s = MakeMapperState(input, graph, used, normalized);
    if (!InitializeModel(options, &tried, &s, &stats)) break;
    GrowModel(options, progress, num_done, &s, &stats, &failures);
    GlobalRefinement(options, /*intermediate=*/!options.full_end_ba, &s, &stats);
    Timer timer;
    stats.num_global_ba_iterations += SelfCalibratingGlobalBA(options, /*intermediate=*/!options.full_end_ba, &s);
    ++stats.num_global_ba;
    stats.num_points_filtered += FilterAllPoints(options, &s);
    stats.time_global_ba_s += timer.ElapsedSeconds();
    const std::vector<image_t> registered = RegisteredImageIds(s.rec);
    for (image_t id : registered) {
      used[graph.ImageIndex(id)] = 1;
      failures.erase(id);
    }
    num_done += registered.size();
    if (static_cast<int>(registered.size()) >= options.min_model_size) {
      result.models.push_back(ExtractModel(s));
    } else {
      for (image_t id : registered)
        discarded[id] = "its model had " + std::to_string(registered.size()) + " images (< min_model_size)";
    }
    if (!options.multiple_models) break;
  }
  std::stable_sort(result.models.begin(), result.models.end(), [](const Reconstruction& a, const Reconstruction& b) {
    return a.images.size() > b.images.size();
  });
  for (image_t id : ids) {
    bool in_model = false;
    for (const Reconstruction& m : result.models) in_model = in_model || m.images.count(id) > 0;
    if (in_model) continue;
    if (discarded.count(id)) {
      result.unregistered[id] = discarded[id];
    } else if (failures.count(id)) {
      result.unregistered[id] = "registration failed: " + failures[id];
    } else if (graph.Neighbors(id).empty()) {
      result.unregistered[id] = "no verified matches with other images";
    } else if (result.models.empty()) {
      result.unregistered[id] = "no initial pair could be reconstructed";
    } else {
      result.unregistered[id] = "too few matches with triangulated points of any model";
    }
  }
  stats.time_total_s = total_timer.ElapsedSeconds();
  return result;
}

}  // namespace psfm
