// `psfm reconstruct` as a library call (Algorithm 1 end to end): extract -> pairs -> match ->
// match graph -> WCDS + normalized-cut clusters -> parallel jobs -> merge -> final BA -> outputs.
// A thin driver: every stage is one call into the features, retrieval, parallel and mapper
// libraries; this file only sequences them, times them and writes the outputs:
//   <output>/sparse/ (COLMAP binary + text), model.ply, match_graph.json, wcds.json,
//   clusters.json, report.json, jobs/<name>/ (one folder per job, see jobs.h)
// With an existing database (ours or COLMAP's) that already holds verified matches, the stages
// before the graph are skipped when no image folder is given.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/fields.h"
#include "core/progress.h"
#include "features/extraction.h"
#include "features/matcher.h"
#include "mapper/incremental_mapper.h"
#include "parallel/gps_alignment.h"
#include "parallel/jobs.h"
#include "parallel/match_graph.h"
#include "parallel/merging.h"
#include "parallel/normalized_cut.h"
#include "parallel/run_report.h"
#include "parallel/wcds.h"
#include "retrieval/gps_pairs.h"
#include "retrieval/pair_selection.h"

namespace psfm {

enum class ReconstructMode { kParallel, kIncremental };
constexpr int EnumCount(ReconstructMode) { return 2; }  // values are 0 .. count - 1 (JSON range check)

struct PipelineOptions {
  std::string image_dir;      // images (optional when the database already has matches)
  std::string output_dir;     // created; all outputs go here
  std::string database_path;  // empty: <output_dir>/database.db
  ReconstructMode mode = ReconstructMode::kParallel;
  int num_threads = 0;        // jobs in parallel, and threads of single-job stages; <= 0: all cores
  uint64_t seed = 0;          // every random stream derives from it
  ExtractionOptions extraction;
  RetrievalOptions retrieval;
  AutoTreeOptions auto_tree;
  bool gps_pairs = true;              // add GPS neighbours to the retrieval pairs when images carry GPS
  GpsPairOptions gps_pair;            // the neighbour rule (retrieval/gps_pairs.h)
  MatchingOptions matching;
  MatchGraphOptions graph;            // min_num_inliers (paper: 50), edge_weight_ratio R_ew
  WcdsOptions wcds;                   // vertex_weight_ratio R_vw
  NormalizedCutOptions clustering;    // cluster_size
  IncrementalMapperOptions mapper;    // per job; seed and num_threads are set per job
  // Parallel mode: the WCDS and cluster jobs end their models with BAs stopped like the
  // intermediate ones (mapper.full_end_ba = false), since the merge's final BA converges the merged
  // model; true: ba.* in full, as psfm map and the incremental mode do. Two runs at once (--threads
  // 1, session 18): jobs CPU 132.7 -> 107.4 s on the 990-image nadir block (merge 35.1 -> 34.5 s,
  // centre RMSE 0.3883 -> 0.3897 GSD), 135.3 -> 122.3 s on the 780-image oblique block (merge
  // 60.5 -> 68.6 s, 0.1505 -> 0.1501 GSD).
  bool full_job_end_ba = false;
  // Parallel mode: the cluster jobs run a local BA after every registration (true, as psfm map,
  // the incremental mode and the WCDS job do) or none (mapper.local_ba = false): a cluster model
  // has at most clustering.cluster_size images, the global BAs at mapper.global_ba_growth refine
  // it while it grows, and the merge's final BA converges the merged model. Measured in session 20
  // (README): see mapper_options.h local_ba.
  bool job_local_ba = false;
  // Parallel mode: the cluster jobs' global BAs each time their model grows by this fraction
  // (IncrementalMapperOptions::global_ba_growth of the cluster jobs); 0: mapper.global_ba_growth.
  double job_global_ba_growth = 0;
  MergeOptions merge;
  GpsAlignmentOptions gps;            // final model into a local metric frame by GPS (default on)
  // Without image_dir the database is only read. false: DatabaseMode::kReadOnly (safe next to a
  // writer, but SQLite's WAL then creates -wal/-shm files beside it and needs shared-memory locks:
  // local file systems only). true: as the jobs open it (DatabaseModeForJobs: SQLite's
  // immutable=1, no locks, no -wal/-shm files, the file untouched; works on NFS/Lustre). The cluster
  // runs set it (the Slurm planning run, plan step and merge job, MPI's rank 0): nothing writes
  // the database while they read it.
  bool immutable_database = false;
  void Check() const;                 // throws InputError naming the bad field
};

// The field list (core/fields.h): JSON, round-trip test, the plain flags of `reconstruct`
// (tools/option_flags.h PipelineFieldFlags).
PSFM_VISIT_FIELDS(PipelineOptions) {
  PSFM_FIELD(image_dir);
  PSFM_FIELD(output_dir);
  PSFM_FIELD(database_path);
  PSFM_FIELD(mode);
  PSFM_FIELD(num_threads);
  PSFM_FIELD(seed);
  PSFM_FIELD(extraction);
  PSFM_FIELD(retrieval);
  PSFM_FIELD(auto_tree);
  PSFM_FIELD(gps_pairs);
  PSFM_FIELD(gps_pair);
  PSFM_FIELD(matching);
  PSFM_FIELD(graph);
  PSFM_FIELD(wcds);
  PSFM_FIELD(clustering);
  PSFM_FIELD(mapper);
  PSFM_FIELD(full_job_end_ba);
  PSFM_FIELD(job_local_ba);
  PSFM_FIELD(job_global_ba_growth);
  PSFM_FIELD(merge);
  PSFM_FIELD(gps);
  PSFM_FIELD(immutable_database);
}

// How RunReconstructionPipeline opens the database: kCreate with an image folder; else kReadOnly,
// or with immutable_database DatabaseModeForJobs (kImmutable, unless a -wal file beside it still
// holds content a writer did not checkpoint: then kReadOnly, which sees it).
DatabaseMode PipelineDatabaseMode(const PipelineOptions& options);

struct PipelineReport {
  bool success = false;
  std::string message;
  std::vector<StageRecord> stages;
  size_t num_images = 0;
  size_t wcds_size = 0;
  double wcds_ratio = 0;
  size_t global_model_images = 0;      // the global (WCDS) job's images: the WCDS, extended when it
                                       // was too small to self-calibrate (parallel/job_plan.h)
  std::vector<size_t> cluster_sizes;
  std::vector<image_t> resection_only; // no match-graph edge: in no job, resected after merging
  std::vector<JobResult> jobs;         // models dropped after merging
  MergeReport merge;
  ModelMetrics metrics;                // Table 2 figures of the final model
  std::map<image_t, std::string> missing;  // image -> reason
  size_t num_jobs_reused = 0;
  GpsAlignmentReport gps;              // GPS geo-referencing of the final model
  std::vector<std::string> warnings;           // e.g. cameras with the default focal length
  bool self_calibration = false;               // intrinsics refined (else fixed, the paper's)
  std::vector<CameraCalibration> intrinsics;   // per camera of the final model: prior -> final
  // JobExecutor::plan_only: the job specs as written (job 0 = the WCDS model), and whether the
  // WCDS job must finish before the others start (their specs name it as calibration_job).
  std::vector<ReconstructionJob> planned_jobs;
  bool wcds_job_first = false;
  // Peak memory of the whole run: the largest stage peak. Each stage resets the kernel's
  // high-water mark, which also lowers what getrusage (and /usr/bin/time) report for the
  // process, so this, not an outside measurement, is the run's peak.
  size_t PeakMemoryBytes() const;
  nlohmann::json ToJson() const;       // the content of report.json
};

// Where the reconstruction jobs of the parallel mode run. The default runs them on
// options.num_threads threads of this process (RunReconstructionJobs). A cluster runner sends
// the same specs elsewhere (MPI ranks) and returns their results, or (a batch system) stops the
// pipeline once the specs are written and merges in a later run.
struct JobExecutor {
  using RunJobs =
      std::function<std::vector<JobResult>(const std::vector<ReconstructionJob>&, const ProgressCallback&)>;
  RunJobs run_jobs;        // independent jobs to completion, results in job order; empty: threads
  // Stop after the stage wcds_clusters with every spec written (jobs/<name>.spec.json; with
  // self-calibration the cluster specs name the WCDS job as their calibration_job, so that all
  // can be submitted at once). The report then holds planned_jobs and no model; nothing else is
  // written.
  bool plan_only = false;
};

// Runs the pipeline; *model receives the final model. Bad input throws InputError.
PipelineReport RunReconstructionPipeline(const PipelineOptions& options, Reconstruction* model,
                                         const ProgressCallback& progress = {}, const JobExecutor& executor = {});

}  // namespace psfm
