// MergeClusters (declared in merging.h): the ClusterMerging procedure of Algorithm 1.
#include <algorithm>
#include <set>
#include <sstream>

#include "core/check.h"
#include "core/random.h"
#include "core/timer.h"
#include "parallel/merging.h"

namespace psfm {
namespace {

struct Candidate {
  size_t index = 0;  // into the cluster list
  std::vector<CommonPoint> common;
};

// Common points of every queued cluster with M, most first (ties: queue order).
std::vector<Candidate> RankCandidates(const MatchSource& matches, const std::vector<ClusterModel>& clusters,
                                      const std::vector<size_t>& queue, const Reconstruction& merged,
                                      MergeReport* report) {
  Timer timer;
  std::vector<Candidate> ranked;
  for (size_t index : queue) {
    CommonPointsStats stats;
    ranked.push_back({index, FindCommonPoints(matches, clusters[index].model, merged, &stats)});
    ++report->num_common_point_queries;
    report->num_matches_loaded += stats.num_matches_loaded;
    report->query_rows_read += stats.rows_read;
    report->query_bytes_read += stats.bytes_read;
    report->max_query_rows_read = std::max(report->max_query_rows_read, stats.rows_read);
    report->max_query_bytes_read = std::max(report->max_query_bytes_read, stats.bytes_read);
  }
  std::stable_sort(ranked.begin(), ranked.end(),
                   [](const Candidate& a, const Candidate& b) { return a.common.size() > b.common.size(); });
  report->time_common_points_s += timer.ElapsedSeconds();
  return ranked;
}

// Tries the ranked candidates in order; merges the first that aligns. Returns its queue entry
// or the queue size if none merged (reasons in *reasons).
bool MergeBest(const std::vector<ClusterModel>& clusters, const std::vector<Candidate>& ranked,
               const MergeOptions& options, int round, Reconstruction* merged, MergeReport* report,
               std::map<std::string, AlignmentSummary>* reasons, size_t* merged_index) {
  for (const Candidate& c : ranked) {
    const ClusterModel& cluster = clusters[c.index];
    AlignmentOptions align = options.alignment;
    align.seed = DeriveSeed(options.alignment.seed, c.index);
    Timer timer;
    const AlignmentReport a = AlignModels(cluster.model, *merged, c.common, align);
    report->time_alignment_s += timer.ElapsedSeconds();
    if (!a.success) {
      (*reasons)[cluster.name] = a.summary;
      ++report->num_failed_attempts;
      continue;
    }
    MergeStep step;
    step.name = cluster.name;
    step.round = round;
    step.num_common_points = a.num_common_points;
    step.num_inliers = a.num_inliers;
    step.rms_error_px = a.rms_error_px;
    step.ref_from_source = a.ref_from_source;
    step.fuse = FuseModel(cluster.model, a.ref_from_source, a.inliers, merged);
    report->merges.push_back(step);
    reasons->erase(cluster.name);
    *merged_index = c.index;
    return true;
  }
  return false;
}

// Why each expected image is missing from the merged model.
void ListMissing(const std::vector<image_t>& expected, const Reconstruction& merged,
                 const std::vector<ClusterModel>& clusters, const std::map<image_t, std::string>& known,
                 MergeReport* report) {
  std::map<image_t, std::string> in_unmerged;
  for (const ClusterModel& c : clusters) {
    auto it = report->unmerged.find(c.name);
    if (it == report->unmerged.end()) continue;
    for (image_t id : RegisteredImageIds(c.model)) in_unmerged[id] = "model " + c.name + " not merged (" + it->second + ")";
  }
  for (image_t id : expected) {
    auto it = merged.images.find(id);
    if (it != merged.images.end() && it->second.registered) continue;
    std::string why;
    if (in_unmerged.count(id)) why = in_unmerged[id];
    else if (known.count(id) && known.at(id).rfind("in no job", 0) == 0) why = known.at(id);
    else if (known.count(id)) why = "not registered by its job (" + known.at(id) + ")";
    else why = "not registered by its job";
    auto rit = report->register_remaining.failed.find(id);
    if (rit != report->register_remaining.failed.end()) why += "; resection: " + rit->second;
    report->missing[id] = why;
  }
}

// Per image, the input models that registered it: 0 the global model, 1 + i cluster i.
std::map<image_t, std::set<int>> ModelsOfImages(const Reconstruction& global, const std::vector<ClusterModel>& clusters) {
  std::map<image_t, std::set<int>> models_of;
  for (image_t id : RegisteredImageIds(global)) models_of[id].insert(0);
  for (size_t i = 0; i < clusters.size(); ++i)
    for (image_t id : RegisteredImageIds(clusters[i].model)) models_of[id].insert(static_cast<int>(i + 1));
  return models_of;
}

}  // namespace

MergeReport MergeClusters(const MatchSource& matches, Reconstruction global, std::vector<ClusterModel> clusters,
                          const std::vector<image_t>& expected_images, const std::map<image_t, std::string>& reasons,
                          const MergeOptions& options, Reconstruction* merged, const ProgressCallback& progress) {
  options.Check();
  PSFM_CHECK(merged != nullptr);
  Timer timer;
  ResetPeakMemory();
  MergeReport report;
  const std::map<image_t, std::set<int>> models_of = ModelsOfImages(global, clusters);
  *merged = std::move(global);
  std::vector<size_t> queue(clusters.size());
  for (size_t i = 0; i < queue.size(); ++i) queue[i] = i;
  if (NumRegisteredImages(*merged) == 0 && !clusters.empty()) {
    // No global model: start from the largest cluster model instead.
    auto largest = std::max_element(queue.begin(), queue.end(), [&](size_t a, size_t b) {
      return NumRegisteredImages(clusters[a].model) < NumRegisteredImages(clusters[b].model);
    });
    report.message = "global model empty; merging started from " + clusters[*largest].name;
    *merged = clusters[*largest].model;
    queue.erase(largest);
  }
  const size_t total = queue.size();
  std::map<std::string, AlignmentSummary> why_not;
  // Merge rounds; after each, a resection pass for the images still missing; clusters that did
  // not merge are retried while the resection registered new images (they now share images
  // with M).
  for (int round = 0;; ++round) {
    while (!queue.empty()) {
      ReportProgress(progress, "merge", total - queue.size(), total);
      const std::vector<Candidate> ranked = RankCandidates(matches, clusters, queue, *merged, &report);
      size_t merged_index = 0;
      if (!MergeBest(clusters, ranked, options, round, merged, &report, &why_not, &merged_index)) break;
      queue.erase(std::find(queue.begin(), queue.end(), merged_index));
    }
    if (!options.resect_unregistered) break;
    std::vector<image_t> candidates;
    for (image_t id : expected_images) {
      auto it = merged->images.find(id);
      if (it == merged->images.end() || !it->second.registered) candidates.push_back(id);
    }
    ReportProgress(progress, "resection", 0, candidates.size());
    const RegisterRemainingReport pass = RegisterRemainingImages(matches, candidates, options.register_remaining, merged);
    ReportProgress(progress, "resection", candidates.size(), candidates.size());
    RegisterRemainingReport& all = report.register_remaining;
    all.registered.insert(all.registered.end(), pass.registered.begin(), pass.registered.end());
    for (image_t id : pass.registered) all.failed.erase(id);
    for (const auto& [id, why] : pass.failed) all.failed[id] = why;
    all.num_new_points += pass.num_new_points;
    all.num_new_observations += pass.num_new_observations;
    if (queue.empty() || pass.registered.empty() || round >= options.max_retry_rounds) break;
    report.num_retry_rounds = round + 1;
  }
  ReportProgress(progress, "merge", total, total);
  for (size_t index : queue) {
    const std::string& name = clusters[index].name;
    report.unmerged[name] = why_not[name].message;
    report.unmerged_details[name] = why_not[name];
  }

  report.track_completion = CompleteCrossModelTracks(matches, models_of, options.track_completion,
                                                     options.register_remaining.mapper, merged);
  if (options.final_bundle_adjustment && NumRegisteredImages(*merged) >= 2) {
    FilterObservations(options.filter_max_reproj_error_px, merged);
    std::map<camera_t, Camera> priors = options.camera_priors;
    for (const auto& [id, camera] : merged->cameras) priors.emplace(id, camera);
    std::set<camera_t> frozen;
    BundleAdjustmentOptions ba = options.ba;
    ba.refine_intrinsics = false;
    SelfCalibrationOptions calibration = options.self_calibration;
    calibration.min_num_images = 2;  // the merged model is complete: only per-camera rules apply
    // A principal point the WCDS model (or the cluster it came from) already refined stays
    // refined; else the final BA tries it (mapper/self_calibration.h).
    PrincipalPointState principal_point;
    for (const auto& [id, camera] : merged->cameras)
      if (priors.count(id) && (camera.cx() != priors.at(id).cx() || camera.cy() != priors.at(id).cy()))
        principal_point.refined = true;
    report.final_ba = SelfCalibratingBundleAdjust(ba, calibration, priors, &frozen, merged, nullptr, &principal_point);
    FilterObservations(options.filter_max_reproj_error_px, merged);
    if (options.final_filter_sigmas > 0) {
      NoiseFilterReport& filter = report.final_filter;
      FilterReprojectionNoise(options.final_filter_sigmas, options.final_filter_min_px, merged, &filter);
      if (filter.num_removed > options.final_filter_min_fraction * filter.num_observations) {
        filter.resolved = true;
        filter.ba = SelfCalibratingBundleAdjust(ba, calibration, priors, &frozen, merged, nullptr, &principal_point);
        FilterObservations(options.filter_max_reproj_error_px, merged);
      }
    }
    report.frozen_cameras = frozen;
    report.principal_point = principal_point;
  }
  UpdateReprojectionErrors(merged);
  ListMissing(expected_images, *merged, clusters, reasons, &report);
  report.success = NumRegisteredImages(*merged) > 0;
  report.io = matches.IoStats();
  report.time_s = timer.ElapsedSeconds();
  report.peak_memory_bytes = PeakMemoryBytes();
  return report;
}

}  // namespace psfm
