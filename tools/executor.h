// Where `psfm reconstruct` runs its reconstruction jobs (--executor): on threads of this process
// (the default, parallel/pipeline.h), as one Slurm job array (executor_slurm.cc), or on the ranks
// of an MPI run (executor_mpi.cc). The jobs are the same specs (jobs/<name>.spec.json) in every
// case, with seeds derived from the job, so every executor gives the same model.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "core/fields.h"
#include "parallel/pipeline.h"

namespace psfm::cli {

// ---- Slurm -----------------------------------------------------------------------------------
// On a shared file system: the stages up to the job plan (extract, pairs, match, graph, WCDS and
// clusters) run as Slurm jobs with --images (see "the stages before the jobs" below), else (a
// database, or --slurm-prepare here) where psfm is called; the WCDS job and the cluster jobs are one job array
// (slurm/jobs.sbatch, element i = line i+1 of slurm/jobs.list); merging, final BA, GPS alignment,
// geo-referencing and the report are one job (slurm/merge.sbatch) with an afterok dependency on
// the array. With self-calibration the WCDS element is submitted first and the cluster elements
// depend on it (they take its intrinsics). Job state is read from psfm's own files, never from
// Slurm's accounting: jobs/<name>/job.json (done), slurm/state/<name>.{running,failed}.
struct SlurmOptions {
  std::string partition;    // sbatch --partition of every job; empty: the cluster's default
  std::string account;      // sbatch --account; empty: the user's default
  std::string time_limit;   // sbatch --time of every job (Slurm's format, e.g. 4:00:00); empty: default
  std::string extra;        // more sbatch options for every job, separated by spaces
  int max_running = 0;      // array elements at once (--array=...%K); 0: no limit
  int mem_per_job_mb = 0;   // --mem of an array element, MiB; 0: JobMemMiB of the largest job
  int merge_mem_mb = 0;     // --mem of the merge job, MiB; 0: JobMemMiB of all keypoints
  // The stages before the jobs (extraction, pairs, matching, then graph/WCDS/clusters with the
  // submission of the jobs) as Slurm jobs (executor_slurm_prepare.cc); with --images only.
  int extract_shards = 0;   // extraction array elements; 0: ShardCount (slurm_estimates.h): ~10 min each
  int match_shards = 0;     // matching array elements; 0: ShardCount of the expected pairs: ~10 min each
  int shard_cpus = 1;       // --cpus-per-task (= --threads) of an extraction or matching element
  int shard_mem_mb = 0;     // --mem of an extraction or matching element, MiB; 0: ExtractMemMiB / MatchMemMiB
  bool wait = false;        // block until the merge job ends, printing progress from the markers
  double poll_s = 2;        // seconds between two looks at the markers and the queue (--wait)
};

// The field list (core/fields.h): the --slurm-* flags (tools/option_flags.h).
PSFM_VISIT_FIELDS(SlurmOptions) {
  PSFM_FIELD(partition);
  PSFM_FIELD(account);
  PSFM_FIELD(time_limit);
  PSFM_FIELD(extra);
  PSFM_FIELD(max_running);
  PSFM_FIELD(mem_per_job_mb);
  PSFM_FIELD(merge_mem_mb);
  PSFM_FIELD(extract_shards);
  PSFM_FIELD(match_shards);
  PSFM_FIELD(shard_cpus);
  PSFM_FIELD(shard_mem_mb);
  PSFM_FIELD(wait);
  PSFM_FIELD(poll_s);
}

// What the submitting run planned (RunReconstructionPipeline with JobExecutor::plan_only).
struct SlurmPlan {
  std::string output_dir;
  std::string database_path;                   // the workspace database (for the estimates)
  std::vector<ReconstructionJob> jobs;         // job 0 = the WCDS model
  bool wcds_job_first = false;                 // the cluster elements depend on the WCDS element
  std::vector<std::string> merge_arguments;    // `psfm reconstruct` arguments of the merge job
  int merge_threads = 1;                       // --cpus-per-task of the merge job
  std::vector<StageRecord> planning_stages;    // extract .. wcds_clusters, as run where psfm was called
};

// ---- Slurm: the stages before the jobs --------------------------------------------------------
// With --images, `--executor slurm` submits (slurm/*.sbatch, state and logs as for the jobs):
//   extract.sbatch  array, element i describes shard i of the sorted image names (slurm/images.list)
//                   into shards/extract/<i>.shard
//   pairs.sbatch    afterok extract: imports the extraction shards into the database (name
//                   order), selects the pairs (vocabulary tree + GPS) into shards/pairs.txt
//   match.sbatch    array afterok pairs: element i matches slice i of the sorted pairs, database
//                   read only, into shards/match/<i>.shard
//   plan.sbatch     afterok match: imports the match shards, runs graph, WCDS and clusters, and
//                   submits the jobs array and the merge (SubmitToSlurm)
// A step is psfm reconstruct with the submitting run's arguments and --slurm-step.
struct SlurmPrepPlan {
  std::string output_dir;
  std::string database_path;
  std::vector<std::string> image_names;     // ListImageFiles, sorted
  std::vector<std::string> step_arguments;  // without --threads / --slurm-step / --slurm-shard
  int step_threads = 1;                     // --threads of the pairs and plan jobs
  int sample_pixels = 0;                    // pixels of the first image as SIFT sees it (memory estimate)
  int max_features = 8192;
  int max_images_per_block = 50;
  size_t expected_pairs = 0;                // for the match shard count
};

// Writes the scripts and slurm/prep.json, submits the four steps (afterok chain) and returns 0;
// with options.wait, waits for them and then for the jobs and the merge.
int SubmitPreparationToSlurm(const SlurmPrepPlan& plan, const SlurmOptions& options);

// The layout a step reads: shard counts and the image names (slurm/prep.json, images.list).
struct SlurmPrepLayout {
  size_t extract_shards = 1, match_shards = 1;
  std::vector<std::string> image_names;
};
SlurmPrepLayout LoadPrepLayout(const std::string& output_dir);

// --resume OUT while the preparation is unfinished (ResumeSlurm calls it): resubmits the
// elements without a result and every step after them (cancelling those that wait on a failed
// element), or only waits when the earlier submission is under way.
int ResumePreparation(const std::string& output_dir, const SlurmOptions& options);

// The stage records the steps wrote (shards/stages.json), and adding one.
std::vector<StageRecord> LoadStepStages(const std::string& output_dir);
void SaveStepStages(const std::string& output_dir, const std::vector<StageRecord>& stages);

// The merge job's report.json: its stages extract, pairs and match (skipped: it only reads the
// database) replaced by the planning run's (slurm/planning_stages.json), so the report shows
// where the time went. No-op without that file.
void AddPlanningStages(const std::string& output_dir, nlohmann::json* report_json);

// Throws InputError unless sbatch, squeue and scancel are on the PATH (checked before planning).
void RequireSlurmCommands();

// Writes slurm/{plan.json,jobs.list,jobs.sbatch,merge.sbatch}, submits the elements whose job is
// not finished and the merge, and returns 0 (or, with options.wait, the merge's outcome: 0 when
// the model is written, 1 when an element or the merge failed).
int SubmitToSlurm(const SlurmPlan& plan, const SlurmOptions& options);

// `--resume OUT`: resubmits the unfinished elements of an earlier submission and the merge
// (cancelling the old merge job, which waits forever on a failed element); or only waits
// (options.wait) when the earlier submission is still under way; 0 when nothing is left to do.
int ResumeSlurm(const std::string& output_dir, const SlurmOptions& options);

// The merge job's runner: loads each finished job folder; a job without one throws InputError
// (so nothing is merged from partial results).
JobExecutor::RunJobs FinishedJobsOnly();

// The command-line arguments of `app` as parsed (option name, then its values), without the
// options in `skip` (long names, e.g. "--executor").
std::vector<std::string> ParsedArguments(const CLI::App& app, const std::vector<std::string>& skip);

// ---- MPI -------------------------------------------------------------------------------------
// True if psfm was built with MPI (CMake option PSFM_WITH_MPI).
bool MpiAvailable();

// Runs `rank0(run_jobs)` on rank 0 of MPI_COMM_WORLD, where run_jobs sends every job to the
// other ranks, largest first, one at a time per rank, and returns the results in job order (each
// loaded from the job's folder, as a resumed run would); the other ranks run jobs until rank 0
// is done. With one rank, rank 0 runs them on threads. Returns rank 0's exit code on rank 0 and 0
// on the others. MPI_Init/MPI_Finalize are called here.
int RunWithMpi(int num_threads, const std::function<int(const JobExecutor::RunJobs&)>& rank0);

}  // namespace psfm::cli
