#include "parallel/jobs.h"

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/check.h"
#include "core/thread_pool.h"
#include "core/timer.h"
#include "features/database.h"
#include "parallel/run_report.h"
#include "scene/colmap_io.h"

namespace fs = std::filesystem;

namespace psfm {
namespace {

constexpr const char* kDoneMarker = "job.json";

// The part of a spec that decides the result (the folder may move).
nlohmann::json SpecKey(const ReconstructionJob& job) {
  nlohmann::json key = JobToJson(job);
  key.erase("output_dir");
  return key;
}

std::vector<Reconstruction> ReadModels(const fs::path& sparse_dir, size_t num_models) {
  std::vector<Reconstruction> models;
  for (size_t k = 0; k < num_models; ++k) models.push_back(ReadColmapModel((sparse_dir / std::to_string(k)).string()));
  return models;
}

void FillModelCounts(JobResult* r) {
  r->num_models = r->models.size();
  r->success = !r->models.empty();
  r->num_registered = r->success ? NumRegisteredImages(r->models[0]) : 0;
  r->num_points3D = r->success ? r->models[0].points3D.size() : 0;
}

// Writes models and done-marker under a temporary name, then renames the folder into place.
void WriteJobFolder(const ReconstructionJob& job, const std::vector<Reconstruction>& models, const JobResult& result) {
  const fs::path final_dir(job.output_dir);
  const fs::path tmp_dir = final_dir.string() + ".tmp";
  fs::remove_all(tmp_dir);
  fs::create_directories(tmp_dir / "sparse");
  for (size_t k = 0; k < models.size(); ++k)
    WriteColmapModel(models[k], (tmp_dir / "sparse" / std::to_string(k)).string(), ColmapFormat::kBinary);
  nlohmann::json marker = {{"spec", JobToJson(job)}, {"result", JobResultToJson(result)}};
  WriteTextFileAtomic((tmp_dir / kDoneMarker).string(), marker.dump(2));
  fs::remove_all(final_dir);
  fs::rename(tmp_dir, final_dir);
}

}  // namespace

void ReconstructionJob::Check() const {
  if (name.empty()) throw InputError("job.name is empty");
  if (database_path.empty()) throw InputError("job " + name + ": database_path is empty");
  if (output_dir.empty()) throw InputError("job " + name + ": output_dir is empty");
  mapper.Check();
}

std::optional<JobResult> LoadJobResult(const ReconstructionJob& job) {
  const fs::path marker = fs::path(job.output_dir) / kDoneMarker;
  if (!fs::exists(marker)) return std::nullopt;
  nlohmann::json j;
  try {
    std::ifstream in(marker);
    in >> j;
  } catch (const std::exception&) {
    return std::nullopt;  // unreadable marker: redo the job
  }
  if (!j.contains("spec") || !j.contains("result")) return std::nullopt;
  ReconstructionJob stored = JobFromJson(j.at("spec"));
  if (SpecKey(stored) != SpecKey(job)) return std::nullopt;
  JobResult result = JobResultFromJson(j.at("result"));
  result.reused = true;
  result.model_dir = (fs::path(job.output_dir) / "sparse").string();
  result.models = ReadModels(result.model_dir, result.num_models);
  FillModelCounts(&result);
  result.message = "reused finished job (" + result.message + ")";
  return result;
}

std::map<camera_t, Camera> CalibratedCameras(const Reconstruction& model, const Database& database) {
  std::map<camera_t, Camera> calibrated;
  for (const auto& [id, camera] : model.cameras) {
    const std::optional<Camera> prior = database.ReadCamera(id);
    if (prior && prior->params != camera.params) calibrated[id] = camera;
  }
  return calibrated;
}

void UseCalibratedCameras(const std::map<camera_t, Camera>& cameras, ReconstructionJob* job) {
  job->cameras = cameras;
  for (const auto& [id, camera] : cameras) job->mapper.self_calibration.fixed_camera_ids.insert(id);
}

ReconstructionJob ResolveCalibrationJob(const ReconstructionJob& job) {
  if (job.calibration_job.empty()) return job;
  const fs::path marker = fs::path(job.calibration_job) / kDoneMarker;
  nlohmann::json j;
  try {
    std::ifstream in(marker);
    if (!in) throw InputError("no file");
    in >> j;
  } catch (const std::exception& e) {
    throw InputError("job " + job.name + ": its calibration job " + job.calibration_job +
                     " has not finished (" + marker.string() + ": " + e.what() + ")");
  }
  ReconstructionJob wcds = JobFromJson(j.at("spec"));
  wcds.output_dir = job.calibration_job;
  const std::optional<JobResult> result = LoadJobResult(wcds);
  if (!result) throw InputError("job " + job.name + ": cannot load its calibration job " + job.calibration_job);
  ReconstructionJob resolved = job;
  resolved.calibration_job.clear();
  if (result->models.empty()) return resolved;  // no WCDS model: the job calibrates on its own
  const Database database(job.database_path, DatabaseModeForJobs(job.database_path));
  UseCalibratedCameras(CalibratedCameras(result->models[0], database), &resolved);
  return resolved;
}

DatabaseMode DatabaseModeForJobs(const std::string& database_path) {
  std::error_code ec;
  const auto wal_size = fs::file_size(database_path + "-wal", ec);
  return !ec && wal_size > 0 ? DatabaseMode::kReadOnly : DatabaseMode::kImmutable;
}

JobResult RunReconstructionJob(const ReconstructionJob& spec, const ProgressCallback& progress) {
  spec.Check();
  const ReconstructionJob job = ResolveCalibrationJob(spec);
  if (std::optional<JobResult> done = LoadJobResult(job)) return *done;
  Timer timer;
  JobResult result;
  result.name = job.name;
  result.num_images = job.image_ids.size();
  MapperResult mapped;
  {
    const Database database(job.database_path, DatabaseModeForJobs(job.database_path));
    MapperInput input = LoadMapperInput(database, job.image_ids, job.mapper.min_num_matches);
    for (const auto& [id, camera] : job.cameras)
      if (input.cameras.count(id)) input.cameras[id] = camera;
    mapped = RunIncrementalMapper(input, job.mapper, progress);
  }
  result.unregistered = mapped.unregistered;
  result.stats = mapped.stats;
  result.models = std::move(mapped.models);
  FillModelCounts(&result);
  std::ostringstream msg;
  if (result.success)
    msg << result.num_registered << "/" << result.num_images << " images, " << result.num_points3D << " points in "
        << result.num_models << " model(s)";
  else
    msg << "no model (" << result.unregistered.size() << " images unregistered)";
  result.message = msg.str();
  result.time_s = timer.ElapsedSeconds();
  result.peak_memory_bytes = PeakMemoryBytes();
  result.model_dir = (fs::path(job.output_dir) / "sparse").string();
  WriteJobFolder(job, result.models, result);
  // Continue with the models as stored, so a fresh run and a resumed run merge identical data.
  result.models = ReadModels(result.model_dir, result.num_models);
  return result;
}

std::vector<JobResult> RunReconstructionJobs(const std::vector<ReconstructionJob>& jobs, int num_threads,
                                             const ProgressCallback& progress) {
  std::vector<JobResult> results(jobs.size());
  // Largest jobs first (longest-processing-time order): the pool does not end on one big job
  // started last. Results stay in input order and do not depend on the schedule.
  std::vector<size_t> order(jobs.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return jobs[a].image_ids.size() > jobs[b].image_ids.size(); });
  std::atomic<size_t> done{0};
  ReportProgress(progress, "jobs", 0, jobs.size());
  // A lone job (the incremental mode) reports its mapper's progress; concurrent jobs would
  // interleave theirs, so they only report when each one ends.
  const ProgressCallback job_progress = jobs.size() == 1 ? progress : ProgressCallback();
  ParallelFor(0, jobs.size(), num_threads, [&](size_t k) {
    const size_t i = order[k];
    try {
      results[i] = RunReconstructionJob(jobs[i], job_progress);
    } catch (const std::exception& e) {
      results[i] = JobResult();
      results[i].name = jobs[i].name;
      results[i].num_images = jobs[i].image_ids.size();
      results[i].message = std::string("job failed: ") + e.what();
    }
    ReportProgress(progress, "jobs", ++done, jobs.size());
  });
  return results;
}

}  // namespace psfm
