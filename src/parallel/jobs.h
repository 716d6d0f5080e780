// Self-contained reconstruction jobs (Algorithm 1, ParallelReconstruction): the WCDS model and
// every cluster are independent incremental-mapper runs.
//
// A job is "spec in, folder out": a ReconstructionJob (database path, image ids, mapper options,
// output folder) serialises to job_spec.json (JobToJson) and its whole result lives in its
// output folder:
//   <output_dir>/sparse/<k>/{cameras,images,points3D}.bin   model k (largest first), COLMAP binary
//   <output_dir>/job.json                                   done-marker: spec + result summary
// (the pipeline also writes the spec alone next to the folder, as <output_dir>.spec.json)
// The folder is written under a temporary name and renamed into place, so job.json exists only
// for complete jobs, and a re-run with the same spec reuses the folder (JobResult::reused).
// Distribution over MPI (or any batch runner) needs no redesign: rank 0 writes the specs, each
// rank runs `psfm reconstruct --job <spec.json>` (RunReconstructionJob) on its share, and
// rank 0 merges once every folder has its job.json (LoadJobResult), exactly as on one machine.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/fields.h"
#include "core/progress.h"
#include "features/database.h"
#include "mapper/incremental_mapper.h"

namespace psfm {

struct ReconstructionJob {
  std::string name;                // e.g. "wcds", "cluster_007"
  std::string database_path;       // workspace database (read only)
  std::vector<image_t> image_ids;  // images to reconstruct (matches among them are loaded)
  IncrementalMapperOptions mapper; // seed already derived for this job
  // Cameras that replace the database's for this job (e.g. the intrinsics self-calibrated on
  // the WCDS model, given to every cluster job with mapper.self_calibration.fixed_camera_ids).
  std::map<camera_t, Camera> cameras;
  // A job folder (the WCDS job's) whose self-calibrated cameras this job takes, fixed, when it
  // starts (ResolveCalibrationJob): for runners that start every job before the WCDS model exists
  // (a Slurm array). Empty: `cameras` is final.
  std::string calibration_job;
  std::string output_dir;          // the job's folder (created)
  void Check() const;              // throws InputError naming the bad field
};

struct JobResult {
  std::string name;
  bool success = false;            // at least one model
  bool reused = false;             // loaded from a finished earlier run
  std::string message;             // failure reason or summary
  std::string model_dir;           // <output_dir>/sparse
  std::vector<Reconstruction> models;           // largest first (empty if not kept in memory)
  std::map<image_t, std::string> unregistered;  // image -> reason
  MapperStats stats;
  size_t num_images = 0;           // images in the job
  size_t num_registered = 0;       // in its largest model
  size_t num_points3D = 0;         // in its largest model
  size_t num_models = 0;
  double time_s = 0;               // wall time of the run (of the original run when reused)
  size_t peak_memory_bytes = 0;    // process peak RSS at the job's end (shared by concurrent jobs)
};

// The field list of JobResult (core/fields.h) for job.json: all but the models (they stay in
// the folder) and unregistered (keyed by image id).
PSFM_VISIT_FIELDS(JobResult) {
  PSFM_FIELD(name);
  PSFM_FIELD(success);
  PSFM_FIELD(reused);
  PSFM_FIELD(message);
  PSFM_FIELD(model_dir);
  PSFM_FIELD(stats);
  PSFM_FIELD(num_images);
  PSFM_FIELD(num_registered);
  PSFM_FIELD(num_points3D);
  PSFM_FIELD(num_models);
  PSFM_FIELD(time_s);
  PSFM_FIELD(peak_memory_bytes);
}


nlohmann::json JobToJson(const ReconstructionJob& job);
ReconstructionJob JobFromJson(const nlohmann::json& json);  // throws InputError on missing fields
nlohmann::json CameraToJson(const Camera& camera);  // {camera_id, width, height, params}
Camera CameraFromJson(const nlohmann::json& json);
nlohmann::json MapperOptionsToJson(const IncrementalMapperOptions& options);
IncrementalMapperOptions MapperOptionsFromJson(const nlohmann::json& json);
nlohmann::json JobResultToJson(const JobResult& result);  // summary, without the models
JobResult JobResultFromJson(const nlohmann::json& json);  // the summary back (models empty)

// The cameras of `model` (the WCDS job's largest model) whose parameters differ from the
// database's: the intrinsics self-calibrated on it.
std::map<camera_t, Camera> CalibratedCameras(const Reconstruction& model, const Database& database);
// Gives `job` those cameras, fixed (mapper.self_calibration.fixed_camera_ids).
void UseCalibratedCameras(const std::map<camera_t, Camera>& cameras, ReconstructionJob* job);
// `job` with its calibration_job replaced by that job's calibrated cameras (UseCalibratedCameras):
// the spec the threaded pipeline writes for it. Throws InputError if that job is not finished.
ReconstructionJob ResolveCalibrationJob(const ReconstructionJob& job);

// How a job opens its database: kImmutable, or kReadOnly while a -wal file beside it holds
// content (a writer that has not checkpointed; immutable readers would not see that content).
DatabaseMode DatabaseModeForJobs(const std::string& database_path);

// Runs one job (or reuses its finished folder). A job never writes its database: it opens it
// with DatabaseMode::kImmutable (network file systems), or kReadOnly while a -wal file holds
// content. Its calibration_job, if any, is resolved first. Never throws for an expected failure (no
// initial pair, too few matches): the result says why. Bad input (missing database) throws.
JobResult RunReconstructionJob(const ReconstructionJob& job, const ProgressCallback& progress = {});

// Loads a finished job folder written for exactly this spec; nullopt if absent or different.
std::optional<JobResult> LoadJobResult(const ReconstructionJob& job);

// Runs the jobs on `num_threads` workers (<= 0: all cores). Each job uses its own
// mapper.num_threads. A failed or throwing job is reported in its result and does not stop the
// others. Results are in job order and do not depend on num_threads.
std::vector<JobResult> RunReconstructionJobs(const std::vector<ReconstructionJob>& jobs, int num_threads,
                                             const ProgressCallback& progress = {});

}  // namespace psfm
