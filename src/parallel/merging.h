// Cluster merging with the global geometric constraint (paper section III-C.3, Algorithm 1
// ClusterMerging): M = global (WCDS) model; repeatedly find the common 3D points of every
// remaining cluster model with M, take the cluster with the most, estimate its similarity to M
// by RANSAC over 3-point Umeyama samples with the bidirectional reprojection error (Eq. 7, 8),
// transform it into M's frame and fuse it; clusters that cannot be merged yet are retried after
// others merged. Then images still unregistered get one more chance by resection, and one
// final global BA refines M.
#pragma once

#include <map>
#include <set>
#include <string>
#include <vector>

#include "ba/bundle_adjustment.h"
#include "core/fields.h"
#include "core/progress.h"
#include "geometry/ransac.h"
#include "mapper/self_calibration.h"
#include "parallel/common_points.h"
#include "parallel/match_source.h"
#include "parallel/register_remaining.h"
#include "parallel/track_completion.h"
#include "scene/scene.h"

namespace psfm {

struct AlignmentOptions {
  double max_error_px = 1.8;       // Eq. 8 inlier threshold r_i, pixels (the paper's 1.8 px)
  int min_common_points = 15;      // fewer common 3D points: not attempted (retried later)
  int min_inliers = 12;            // fewer RANSAC inliers: alignment failed
  double min_inlier_ratio = 0.1;   // RANSAC's assumed worst inlier ratio (caps iterations), 0..1
  int max_iterations = 2000;       // RANSAC iteration cap
  int max_correspondences = 5000;  // most-voted pairs used by RANSAC (0: all), for speed
  uint64_t seed = 0;               // RANSAC stream
  // Diagnosis of a failed alignment: RANSAC again with the threshold multiplied by this, to
  // tell a threshold that is too tight for the models' disagreement (many loose inliers) from
  // wrong common points (few at any threshold). >= 1.
  double diagnostic_threshold_factor = 8;
  void Check() const;              // throws InputError naming the bad field
};

// The field list (core/fields.h): the CLI flags of `reconstruct` (tools/field_flags.h).
PSFM_VISIT_FIELDS(AlignmentOptions) {
  PSFM_FIELD(max_error_px);
  PSFM_FIELD(min_common_points);
  PSFM_FIELD(min_inliers);
  PSFM_FIELD(min_inlier_ratio);
  PSFM_FIELD(max_iterations);
  PSFM_FIELD(max_correspondences);
  PSFM_FIELD(seed);
  PSFM_FIELD(diagnostic_threshold_factor);
}

// What an alignment attempt found, without the point lists (kept for the report).
struct AlignmentSummary {
  size_t num_common_points = 0;         // distinct (source, reference) pairs
  size_t num_unique_common_points = 0;  // one-to-one pairs (UniqueCommonPoints)
  size_t num_inliers = 0;               // one-to-one inliers at max_error_px
  double rms_error_px = 0;              // sqrt(mean r_i^2) over the inliers (Eq. 8)
  double median_error_px = 0;           // median r_i over all common pairs under the estimate
  double scale = 0;                     // of the estimate (0: none)
  // Failed alignments only: the diagnostic RANSAC at loose_threshold_px.
  double loose_threshold_px = 0;
  size_t num_loose_inliers = 0;          // one-to-one
  double loose_median_error_px = 0;      // median r_i over all common pairs under that estimate
  std::string message;                  // empty on success, else why it failed
};

struct AlignmentReport {
  bool success = false;
  Sim3d ref_from_source;
  size_t num_common_points = 0;     // distinct pairs offered to RANSAC
  size_t num_inliers = 0;
  double rms_error_px = 0;          // sqrt(mean r_i^2) over the inliers (Eq. 8)
  std::vector<CommonPoint> inliers; // one per source point, most votes first kept
  std::string message;
  AlignmentSummary summary;         // the figures above plus the error distribution / diagnosis
};

// Estimates ref_from_source from common points (Eq. 7 on samples, Eq. 8 as inlier test, final
// Umeyama on all inliers).
AlignmentReport AlignModels(const Reconstruction& source, const Reconstruction& reference,
                            const std::vector<CommonPoint>& common, const AlignmentOptions& options);

struct FuseStats {
  size_t num_new_images = 0;      // registered images added to the reference
  size_t num_merged_points = 0;   // source points fused into existing reference points
  size_t num_new_points = 0;      // source points added as new reference points
  size_t num_new_observations = 0;
};

// Transforms `source` by ref_from_source and fuses it into `reference`: images not registered
// in the reference are added with their transformed pose (registered ones keep the reference
// pose); each source point is fused with its common reference point (`inliers`, or a shared
// keypoint), otherwise added as a new point. Keypoints already observing another point are left.
FuseStats FuseModel(const Reconstruction& source, const Sim3d& ref_from_source,
                    const std::vector<CommonPoint>& inliers, Reconstruction* reference);

// One candidate of the merge queue: a model of one cluster job.
struct ClusterModel {
  std::string name;     // e.g. "cluster_003" or "cluster_003/1" for a job's second model
  Reconstruction model;
};

// MergeOptions::ba's defaults: BundleAdjustmentOptions with function_tolerance 1e-5 and a first
// trust-region radius of 1e8: the merged model is locally at its clusters' optima, what is left
// is the low-frequency bend of the merge chain, which radius 1e4 damps for ~9 iterations
// (CeresBundleAdjustmentOptions::initial_trust_region_radius).
inline BundleAdjustmentOptions FinalBundleAdjustmentDefaults() {
  BundleAdjustmentOptions ba;
  ba.function_tolerance = 1e-5;
  ba.ceres.initial_trust_region_radius = 1e8;
  return ba;
}

struct MergeOptions {
  AlignmentOptions alignment;
  RegisterRemainingOptions register_remaining;
  bool resect_unregistered = true;       // second chance for images missing after merging
  // After a resection pass, clusters that did not merge are tried again (the resected images
  // are now shared with M, which gives common points) and resection is repeated, up to this
  // many extra rounds while something changes. 0: no retry.
  int max_retry_rounds = 2;
  // Cross-cluster track completion before the final BA (track_completion.h), with the
  // thresholds of register_remaining.mapper.
  TrackCompletionOptions track_completion;
  bool final_bundle_adjustment = true;   // Algorithm 1's final BA
  double filter_max_reproj_error_px = 4; // observations above are removed before and after the final BA
  // The noise filter after the final BA. The 4 px filter suits clean images; real ones carry a
  // tail of observations within 4 px yet far outside the reprojection noise (boruszyn_kap: median
  // 0.60 px, so sigma 0.51 px per axis, yet 13% beyond 2 px, at every feature scale and image
  // radius). sigma = the median of the studentized errors / 1.1774 (the median of the norm of a
  // 2-D Gaussian error: Rayleigh). An observation of a point seen L times is studentized by
  // dividing its error by sqrt(1 - 3 / (2 L)): the point's 3 coordinates absorb 3 of its track's
  // 2 L measurements, so the BA leaves that share of the noise variance in the residuals (a
  // two-view point a quarter). Observations whose studentized error exceeds
  // final_filter_sigmas x sigma and whose plain error exceeds final_filter_min_px are removed:
  // 0.03% of Gaussian errors at 4 sigma. Without the studentization (until session 15) sigma came
  // out 0.82x the true noise on the synthetic blocks and "4 sigma" removed 0.5% of their
  // Gaussian errors, which cost 1% of centre accuracy and, above final_filter_min_fraction, a
  // second BA. When more than final_filter_min_fraction of all observations went, the final BA
  // is solved again. final_filter_sigmas = 0: off.
  double final_filter_sigmas = 4;
  double final_filter_min_px = 1.5;
  double final_filter_min_fraction = 0.005;
  // The final BA (ba.refine_intrinsics is ignored). It stops at a relative cost change of 1e-5
  // (the mapper's full BAs: 1e-6): on the 990-image nadir / 780-image oblique blocks 9 / 8
  // iterations instead of 14 / 13, 23.6 / 31.2 s instead of 34.2 / 48.8 s, the same centre RMSE
  // (0.38 / 0.15 GSD) and final reprojection RMSE within 1e-4 px (session 14).
  BundleAdjustmentOptions ba = FinalBundleAdjustmentDefaults();
  // Self-calibration in the final BA (off: fixed intrinsics), bounded around camera_priors
  // (cameras without a prior there: around their values in the merged model).
  SelfCalibrationOptions self_calibration;
  // Run data, not an option: the pipeline fills it from the database's cameras (pipeline.cc), so
  // it is not in the field list below (no JSON, no flag; option_fields_test counts it apart).
  std::map<camera_t, Camera> camera_priors;
  void Check() const;
};

// The field list (core/fields.h): JSON, round-trip test; every member but camera_priors.
PSFM_VISIT_FIELDS(MergeOptions) {
  PSFM_FIELD(alignment);
  PSFM_FIELD(register_remaining);
  PSFM_FIELD(resect_unregistered);
  PSFM_FIELD(max_retry_rounds);
  PSFM_FIELD(track_completion);
  PSFM_FIELD(final_bundle_adjustment);
  PSFM_FIELD(filter_max_reproj_error_px);
  PSFM_FIELD(final_filter_sigmas);
  PSFM_FIELD(final_filter_min_px);
  PSFM_FIELD(final_filter_min_fraction);
  PSFM_FIELD(ba);
  PSFM_FIELD(self_calibration);
}

struct MergeStep {
  std::string name;
  int round = 0;                  // queue pass in which it merged (0 = first)
  size_t num_common_points = 0;
  size_t num_inliers = 0;
  double rms_error_px = 0;
  Sim3d ref_from_source;
  FuseStats fuse;
};

// What the noise filter after the final BA did (MergeOptions::final_filter_sigmas).
struct NoiseFilterReport {
  bool applied = false;           // the filter ran (final BA done, filter on)
  size_t num_observations = 0;    // observations before it
  size_t num_removed = 0;
  double mean_before_px = 0;      // mean reprojection error before it
  double median_px = 0;           // of the plain errors
  double studentized_median_px = 0;  // of the errors studentized by their track length
  double sigma_px = 0;            // per axis, studentized median / 1.1774
  double threshold_px = 0;        // max(final_filter_min_px, final_filter_sigmas x sigma_px): the
                                  // limit of the studentized error (of the plain one: the floor)
  bool resolved = false;          // the final BA was solved again
  BundleAdjustmentSummary ba;     // that second solve
};

// Removes the observations of `rec` beyond the noise threshold (see MergeOptions); fills all of
// *report but `resolved` and `ba`.
void FilterReprojectionNoise(double sigmas, double min_px, Reconstruction* rec, NoiseFilterReport* report);

struct MergeReport {
  bool success = false;                         // a merged model exists
  std::vector<MergeStep> merges;                // in merge order
  std::map<std::string, std::string> unmerged;  // cluster model -> reason
  std::map<std::string, AlignmentSummary> unmerged_details;  // its last alignment attempt
  size_t num_failed_attempts = 0;               // alignment attempts that failed (all rounds)
  int num_retry_rounds = 0;                     // merge rounds run after a resection pass
  RegisterRemainingReport register_remaining;
  TrackCompletionReport track_completion;
  BundleAdjustmentSummary final_ba;
  std::set<camera_t> frozen_cameras;            // left the final BA's self-calibration bounds
  PrincipalPointState principal_point;          // the final BA's principal point: refined, trial
  NoiseFilterReport final_filter;               // the noise filter after the final BA
  std::map<image_t, std::string> missing;       // expected image -> why it is not in the model
  size_t num_common_point_queries = 0;
  size_t num_matches_loaded = 0;                // summed over all queries
  // Database reads of the common-point queries: match blobs (rows) and bytes, summed and the
  // largest single query; `io` is the match source's own count over the whole merge (queries,
  // resection, track completion; the one-time pair index; cache hits).
  size_t query_rows_read = 0;
  size_t query_bytes_read = 0;
  size_t max_query_rows_read = 0;
  size_t max_query_bytes_read = 0;
  MatchIoStats io;
  double time_s = 0;
  double time_common_points_s = 0;
  double time_alignment_s = 0;
  size_t peak_memory_bytes = 0;                 // process peak RSS during the merge (VmHWM)
  std::string message;
};

// The keys of the "merge" section of report.json (run_report.h: MergeReportToJson /
// MergeReportFromJson). frozen_cameras and missing are written elsewhere (intrinsics,
// missing_images); register_remaining.failed and the counts not listed are not written.
PSFM_REPORT_FIELDS(MergeStep) {
  PSFM_KEY(name, "cluster");
  PSFM_KEY(round, "round");
  PSFM_KEY(num_common_points, "common_points");
  PSFM_KEY(num_inliers, "inliers");
  PSFM_KEY(rms_error_px, "rms_error_px");
  PSFM_KEY(ref_from_source.scale, "scale");
  PSFM_KEY(fuse.num_new_images, "new_images");
  PSFM_KEY(fuse.num_merged_points, "fused_points");
  PSFM_KEY(fuse.num_new_points, "new_points");
}
PSFM_REPORT_FIELDS(AlignmentSummary) {
  PSFM_KEY(message, "reason");
  PSFM_KEY(num_common_points, "common_points");
  PSFM_KEY(num_unique_common_points, "one_to_one_common_points");
  PSFM_KEY(num_inliers, "similarity_inliers");
  PSFM_KEY(rms_error_px, "inlier_rms_error_px");
  PSFM_KEY(median_error_px, "median_error_px");
  PSFM_KEY(scale, "scale");
  PSFM_KEY(loose_threshold_px, "loose_threshold_px");
  PSFM_KEY(num_loose_inliers, "loose_inliers");
  PSFM_KEY(loose_median_error_px, "loose_median_error_px");
}
PSFM_REPORT_FIELDS(MergeReport) {
  PSFM_KEY(success, "success");
  PSFM_KEY(message, "message");
  PSFM_KEY(merges, "merges");
  PSFM_KEY(unmerged, "unmerged");
  PSFM_KEY(unmerged_details, "unmerged_details");
  PSFM_KEY(num_failed_attempts, "failed_attempts");
  PSFM_KEY(num_retry_rounds, "retry_rounds");
  PSFM_KEY(register_remaining.registered, "resected_images");
  PSFM_KEY(register_remaining.num_new_points, "resection_new_points");
  PSFM_KEY(track_completion.num_pairs, "track_completion/pairs");
  PSFM_KEY(track_completion.num_matches, "track_completion/matches");
  PSFM_KEY(track_completion.num_merged, "track_completion/merged_points");
  PSFM_KEY(track_completion.num_continued, "track_completion/continued_observations");
  PSFM_KEY(track_completion.num_created, "track_completion/created_points");
  PSFM_KEY(track_completion.num_points_before, "track_completion/points_before");
  PSFM_KEY(track_completion.num_points_after, "track_completion/points_after");
  PSFM_KEY(track_completion.time_s, "track_completion/time_s");
  PSFM_KEY(final_ba.success, "final_ba/success");
  PSFM_KEY(final_ba.initial_rmse_px, "final_ba/initial_rmse_px");
  PSFM_KEY(final_ba.final_rmse_px, "final_ba/final_rmse_px");
  PSFM_KEY(final_ba.num_iterations, "final_ba/iterations");
  PSFM_KEY(final_ba.solver, "final_ba/solver");
  PSFM_KEY(final_ba.dense_library, "final_ba/dense_library");
  PSFM_KEY(final_ba.covisibility, "final_ba/covisibility");
  PSFM_KEY(final_ba.time_s, "final_ba/time_s");
  PSFM_KEY(final_filter.applied, "final_filter/applied");
  PSFM_KEY(final_filter.num_observations, "final_filter/observations");
  PSFM_KEY(final_filter.num_removed, "final_filter/removed");
  PSFM_KEY(final_filter.mean_before_px, "final_filter/mean_error_before_px");
  PSFM_KEY(final_filter.median_px, "final_filter/median_error_px");
  PSFM_KEY(final_filter.studentized_median_px, "final_filter/studentized_median_error_px");
  PSFM_KEY(final_filter.sigma_px, "final_filter/sigma_px");
  PSFM_KEY(final_filter.threshold_px, "final_filter/threshold_px");
  PSFM_KEY(final_filter.resolved, "final_filter/ba_solved_again");
  PSFM_KEY(final_filter.ba.final_rmse_px, "final_filter/ba_final_rmse_px");
  PSFM_KEY(final_filter.ba.num_iterations, "final_filter/ba_iterations");
  PSFM_KEY(final_filter.ba.time_s, "final_filter/ba_time_s");
  PSFM_KEY(principal_point.refined, "principal_point/refined");
  PSFM_KEY(principal_point.last_trial.tried, "principal_point/trial/tried");
  PSFM_KEY(principal_point.last_trial.kept, "principal_point/trial/kept");
  PSFM_KEY(principal_point.last_trial.num_images, "principal_point/trial/images");
  PSFM_KEY(principal_point.last_trial.rmse_before_px, "principal_point/trial/rmse_before_px");
  PSFM_KEY(principal_point.last_trial.rmse_after_px, "principal_point/trial/rmse_after_px");
  PSFM_KEY(principal_point.last_trial.num_iterations, "principal_point/trial/iterations");
  PSFM_KEY(principal_point.last_trial.reason, "principal_point/trial/reason");
  PSFM_KEY(num_common_point_queries, "common_point_queries");
  PSFM_KEY(num_matches_loaded, "matches_loaded");
  PSFM_KEY(query_rows_read, "query_io/rows_read");
  PSFM_KEY(query_bytes_read, "query_io/bytes_read");
  PSFM_KEY(max_query_rows_read, "query_io/max_rows_per_query");
  PSFM_KEY(max_query_bytes_read, "query_io/max_bytes_per_query");
  PSFM_KEY(io.index_rows, "match_source_io/index_rows");
  PSFM_KEY(io.index_bytes, "match_source_io/index_bytes");
  PSFM_KEY(io.rows_read, "match_source_io/rows_read");
  PSFM_KEY(io.bytes_read, "match_source_io/bytes_read");
  PSFM_KEY(io.cache_hits, "match_source_io/cache_hits");
  PSFM_KEY(io.num_queries, "match_source_io/queries");
  PSFM_KEY(io.max_rows_per_query, "match_source_io/max_rows_per_query");
  PSFM_KEY(io.peak_cache_bytes, "match_source_io/peak_cache_bytes");
  PSFM_KEY(time_s, "time_s");
  PSFM_KEY(time_common_points_s, "time_common_points_s");
  PSFM_KEY(time_alignment_s, "time_alignment_s");
  PSFM_KEY(peak_memory_bytes, "peak_memory_bytes");
}

// Algorithm 1 ClusterMerging. `global` is M's start (the WCDS model); `expected_images` are
// all images that should end in the model (for the missing list); `reasons` are known causes
// for images (e.g. from the jobs' unregistered lists) used when they stay missing.
MergeReport MergeClusters(const MatchSource& matches, Reconstruction global, std::vector<ClusterModel> clusters,
                          const std::vector<image_t>& expected_images,
                          const std::map<image_t, std::string>& reasons, const MergeOptions& options,
                          Reconstruction* merged, const ProgressCallback& progress = {});

// Removes observations with reprojection error above max_error_px (and points left with < 2).
size_t FilterObservations(double max_error_px, Reconstruction* rec);

}  // namespace psfm
