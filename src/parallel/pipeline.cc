#include "parallel/pipeline.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "core/check.h"
#include "core/random.h"
#include "core/thread_pool.h"
#include "core/timer.h"
#include "parallel/job_plan.h"
#include "parallel/prepare_steps.h"
#include "scene/colmap_io.h"
#include "scene/ply.h"

namespace fs = std::filesystem;

namespace psfm {
namespace {

// Times one stage and measures its peak memory on its own.
class Stage {
 public:
  Stage(const std::string& name, PipelineReport* report) : report_(report) {
    record_.name = name;
    ResetPeakMemory();
    cpu_start_ = ProcessCpuSeconds();
  }
  void Finish(const std::string& summary, bool skipped = false) {
    record_.time_s = timer_.ElapsedSeconds();
    record_.cpu_s = ProcessCpuSeconds() - cpu_start_;
    record_.peak_memory_bytes = PeakMemoryBytes();
    record_.summary = summary;
    record_.skipped = skipped;
    report_->stages.push_back(record_);
  }

 private:
  PipelineReport* report_;
  StageRecord record_;
  Timer timer_;
  double cpu_start_ = 0;
};

std::string DatabasePath(const PipelineOptions& o) {
  return o.database_path.empty() ? (fs::path(o.output_dir) / "database.db").string() : o.database_path;
}

// extract -> pairs -> match, or nothing when the database already has verified matches and no
// image folder is given.
void PrepareDatabase(const PipelineOptions& o, Database* db, PipelineReport* report, const ProgressCallback& progress) {
  if (o.image_dir.empty()) {
    if (db->NumImages() == 0) throw InputError(db->path() + ": no images in the database and no --images folder");
    if (db->ReadTwoViewGeometryNumInliers().empty())
      throw InputError(db->path() + ": no verified matches in the database and no --images folder");
    for (const char* name : {"extract", "pairs", "match"}) Stage(name, report).Finish("existing database", true);
    return;
  }
  ExtractionOptions extraction = o.extraction;
  extraction.num_threads = o.num_threads;
  Stage extract("extract", report);
  const ExtractionSummary ex = ExtractFeatures(o.image_dir, db, extraction, progress);
  extract.Finish(std::to_string(ex.num_extracted) + " extracted, " + std::to_string(ex.num_already_done) +
                 " already in the database, " + std::to_string(ex.failed.size()) + " failed" +
                 (ex.warnings.empty() ? "" : "; " + std::to_string(ex.warnings.size()) +
                                                 " camera(s) with the default focal length 1.2 x max side"));
  for (const std::string& warning : ex.warnings) report->warnings.push_back(warning);
  Stage pairs("pairs", report);
  std::string pair_summary;
  const ImagePairList selected = SelectPipelinePairs(o, *db, progress, &pair_summary);
  pairs.Finish(pair_summary);
  Stage match("match", report);
  MatchingOptions matching = o.matching;
  matching.num_threads = o.num_threads;
  const MatchingSummary ms = MatchAndVerifyPairs(db, selected, matching, progress);
  match.Finish(std::to_string(ms.num_pairs_verified) + " verified pairs, " + std::to_string(ms.num_pairs_skipped) +
               " already verified");
}

ReconstructionJob MakeJob(const PipelineOptions& o, const std::string& name, std::vector<image_t> ids,
                          size_t index, int inner_threads) {
  ReconstructionJob job;
  job.name = name;
  job.database_path = fs::absolute(DatabasePath(o)).string();
  std::sort(ids.begin(), ids.end());
  job.image_ids = std::move(ids);
  job.mapper = o.mapper;
  job.mapper.seed = DeriveSeed(o.seed, index);
  job.mapper.num_threads = inner_threads;
  job.mapper.ba.num_threads = inner_threads;
  job.output_dir = (fs::path(o.output_dir) / "jobs" / name).string();
  return job;
}

std::vector<image_t> ImageIdsOf(const MatchGraph& graph, const std::vector<int>& vertices) {
  std::vector<image_t> ids;
  for (int v : vertices) ids.push_back(graph.vertices[v].image_id);
  return ids;
}

// WCDS + clusters -> job specs (job 0 = the WCDS model); writes wcds.json and clusters.json.
std::vector<ReconstructionJob> PlanParallelJobs(const PipelineOptions& o, const MatchGraph& graph,
                                                PipelineReport* report) {
  Stage stage("wcds_clusters", report);
  const WcdsResult wcds = ExtractWcds(graph, o.wcds);
  const ClusteringResult clusters = NormalizedCutClustering(graph, o.clustering);
  WriteTextFileAtomic((fs::path(o.output_dir) / "wcds.json").string(), WcdsToJson(graph, wcds, o.wcds).dump(2));
  WriteTextFileAtomic((fs::path(o.output_dir) / "clusters.json").string(),
                      ClustersToJson(graph, clusters, o.clustering).dump(2));
  const size_t min_global_images =
      o.mapper.self_calibration.enabled ? 2 * static_cast<size_t>(o.mapper.self_calibration.min_num_images) : 0;
  const JobPlan plan = PlanJobImages(graph, wcds, clusters, min_global_images);
  const size_t wcds_size = plan.wcds_images.size() - plan.num_wcds_extension;
  report->wcds_size = wcds_size;
  report->wcds_ratio = graph.NumVertices() > 0 ? static_cast<double>(wcds_size) / graph.NumVertices() : 0;
  report->global_model_images = plan.wcds_images.size();
  report->resection_only = plan.resection_only;
  std::vector<ReconstructionJob> jobs;
  jobs.push_back(MakeJob(o, "wcds", plan.wcds_images, 0, 1));
  for (size_t c = 0; c < plan.clusters.size(); ++c) {
    char name[32];
    std::snprintf(name, sizeof(name), "cluster_%03zu", c);
    jobs.push_back(MakeJob(o, name, plan.clusters[c], c + 1, 1));
    jobs.back().mapper.local_ba = o.job_local_ba;  // the WCDS job keeps its local BAs
    if (o.job_global_ba_growth > 0) jobs.back().mapper.global_ba_growth = o.job_global_ba_growth;
    report->cluster_sizes.push_back(plan.clusters[c].size());
  }
  for (ReconstructionJob& job : jobs) job.mapper.full_end_ba = o.full_job_end_ba;
  std::ostringstream s;
  s << "WCDS " << wcds_size << " images ("
    << 100 * report->wcds_ratio << "%), " << plan.clusters.size() << " clusters";
  if (plan.num_wcds_extension > 0)
    s << "; global model extended by " << plan.num_wcds_extension << " strongest neighbours to "
      << plan.wcds_images.size() << " images to self-calibrate";
  if (!plan.resection_only.empty())
    s << ", " << plan.resection_only.size() << " images without a match-graph edge left to resection";
  stage.Finish(s.str());
  return jobs;
}

// Splits the job models into M's start (the WCDS job's largest model) and merge candidates.
void CollectModels(std::vector<JobResult>* jobs, Reconstruction* global, std::vector<ClusterModel>* clusters,
                   std::map<image_t, std::string>* reasons) {
  for (JobResult& job : *jobs) {
    for (size_t k = 0; k < job.models.size(); ++k) {
      if (job.name == "wcds" && k == 0) {
        *global = std::move(job.models[k]);
        continue;
      }
      clusters->push_back({k == 0 ? job.name : job.name + "/" + std::to_string(k), std::move(job.models[k])});
    }
    job.models.clear();
    if (job.name == "wcds") continue;  // cluster jobs cover every image: their reasons count
    for (const auto& [id, why] : job.unregistered) (*reasons)[id] = job.name + ": " + why;
    if (!job.success)
      for (const auto& [id, why] : job.unregistered) (*reasons)[id] = job.name + " failed (" + job.message + ")";
  }
}

// Self-calibration in the parallel pipeline: the WCDS job (which spans the survey) runs first
// and calibrates the cameras; every cluster job then gets those intrinsics, fixed, so the
// clusters share one camera and agree at the merge threshold. A camera the WCDS model could not
// calibrate (too few images or observations, or it left its bounds) keeps its database values
// and is self-calibrated by the cluster jobs themselves.
void CalibrateOnWcds(const PipelineOptions& o, const Database& db, const JobExecutor::RunJobs& run_jobs,
                     std::vector<ReconstructionJob>* jobs, PipelineReport* report, const ProgressCallback& progress) {
  ReconstructionJob& wcds = (*jobs)[0];
  wcds.mapper.num_threads = wcds.mapper.ba.num_threads = ResolveThreads(o.num_threads);
  WriteTextFileAtomic(wcds.output_dir + ".spec.json", JobToJson(wcds).dump(2));
  std::vector<JobResult> first = run_jobs({wcds}, progress);
  report->jobs.push_back(std::move(first[0]));
  const JobResult& result = report->jobs.back();
  if (result.models.empty()) return;  // the clusters then calibrate on their own
  const std::map<camera_t, Camera> calibrated = CalibratedCameras(result.models[0], db);
  for (size_t j = 1; j < jobs->size(); ++j) UseCalibratedCameras(calibrated, &(*jobs)[j]);
}

// JobExecutor::plan_only: every spec written, the cluster specs resolving the WCDS job's
// calibration when they start (the same specs CalibrateOnWcds gives them, see
// ResolveCalibrationJob).
void PlanOnly(const PipelineOptions& o, std::vector<ReconstructionJob> jobs, PipelineReport* report) {
  report->wcds_job_first = o.mapper.self_calibration.enabled && !jobs.empty();
  if (report->wcds_job_first) {
    jobs[0].mapper.num_threads = jobs[0].mapper.ba.num_threads = ResolveThreads(o.num_threads);
    for (size_t j = 1; j < jobs.size(); ++j) jobs[j].calibration_job = jobs[0].output_dir;
  }
  for (const ReconstructionJob& job : jobs) WriteTextFileAtomic(job.output_dir + ".spec.json", JobToJson(job).dump(2));
  report->planned_jobs = std::move(jobs);
  report->success = true;
  report->message = std::to_string(report->planned_jobs.size()) + " job specs written";
}

// A camera the WCDS model was too small to calibrate but the clusters calibrated: the global
// model takes the values of the largest cluster model that has it, and is re-adjusted with
// them (fixed), so M and the clusters share one camera before merging (the merge keeps M's).
void AdoptClusterCalibration(const Database& db, const PipelineOptions& o, const std::vector<ClusterModel>& clusters,
                             Reconstruction* global) {
  bool changed = false;
  for (auto& [id, camera] : global->cameras) {
    const std::optional<Camera> prior = db.ReadCamera(id);
    if (!prior || prior->params != camera.params) continue;  // calibrated on the WCDS model
    size_t best = 0;
    for (const ClusterModel& c : clusters) {
      auto it = c.model.cameras.find(id);
      if (it == c.model.cameras.end() || it->second.params == prior->params) continue;
      const size_t n = NumRegisteredImages(c.model);
      if (n > best) best = n, camera = it->second, changed = true;
    }
  }
  if (!changed || NumRegisteredImages(*global) < 2) return;
  BundleAdjustmentOptions ba = o.merge.ba;
  ba.refine_intrinsics = false;
  ba.num_threads = o.num_threads;
  GlobalBundleAdjust(ba, global);
  FilterObservations(o.merge.filter_max_reproj_error_px, global);
}

// "; noise filter: 4.1% of the observations beyond 2.02 px (4 sigma) removed" or "".
std::string NoiseFilterSummary(const MergeReport& merge) {
  const NoiseFilterReport& f = merge.final_filter;
  if (!f.applied || f.num_observations == 0) return "";
  char text[160];
  std::snprintf(text, sizeof(text), "; noise filter: %.1f%% of the observations beyond %.2f px removed%s",
                100.0 * f.num_removed / f.num_observations, f.threshold_px, f.resolved ? ", BA solved again" : "");
  return text;
}

void RunJobsAndMerge(const PipelineOptions& o, const Database& db, const MatchGraph& graph,
                     std::vector<ReconstructionJob> jobs, const JobExecutor& executor, Reconstruction* model,
                     PipelineReport* report, const ProgressCallback& progress) {
  Stage run("jobs", report);
  const JobExecutor::RunJobs run_jobs =
      executor.run_jobs ? executor.run_jobs
                        : [&o](const std::vector<ReconstructionJob>& batch, const ProgressCallback& p) {
                            return RunReconstructionJobs(batch, o.num_threads, p);
                          };
  const bool calibrate_first = o.mapper.self_calibration.enabled && !jobs.empty();
  if (calibrate_first) CalibrateOnWcds(o, db, run_jobs, &jobs, report, progress);
  const size_t first_job = calibrate_first ? 1 : 0;
  for (size_t j = first_job; j < jobs.size(); ++j)
    WriteTextFileAtomic(jobs[j].output_dir + ".spec.json", JobToJson(jobs[j]).dump(2));
  std::vector<JobResult> results =
      run_jobs(std::vector<ReconstructionJob>(jobs.begin() + first_job, jobs.end()), progress);
  for (JobResult& r : results) report->jobs.push_back(std::move(r));
  size_t ok = 0;
  for (const JobResult& j : report->jobs) {
    ok += j.success;
    report->num_jobs_reused += j.reused;
  }
  run.Finish(std::to_string(ok) + "/" + std::to_string(jobs.size()) + " jobs with a model, " +
             std::to_string(report->num_jobs_reused) + " reused" +
             (calibrate_first ? ", intrinsics self-calibrated on the WCDS model first" : ""));
  Stage merge("merge", report);
  Reconstruction global;
  std::vector<ClusterModel> clusters;
  std::map<image_t, std::string> reasons;
  CollectModels(&report->jobs, &global, &clusters, &reasons);
  if (o.mapper.self_calibration.enabled) AdoptClusterCalibration(db, o, clusters, &global);
  const std::vector<image_t> expected = ImageIdsOf(graph, [&] {
    std::vector<int> all(graph.NumVertices());
    for (size_t v = 0; v < all.size(); ++v) all[v] = static_cast<int>(v);
    return all;
  }());
  for (size_t v = 0; v < graph.NumVertices(); ++v)
    if (graph.adjacency[v].empty())
      reasons[graph.vertices[v].image_id] =
          "in no job: no match-graph edge (no pair with >= " + std::to_string(o.graph.min_num_inliers) + " inliers)";
  MergeOptions merge_options = o.merge;
  merge_options.ba.num_threads = o.num_threads;
  merge_options.self_calibration = o.mapper.self_calibration;
  merge_options.register_remaining.mapper = o.mapper;  // one set of registration thresholds
  merge_options.self_calibration.fixed_camera_ids.clear();
  for (const Camera& camera : db.ReadAllCameras()) merge_options.camera_priors[camera.camera_id] = camera;
  const DatabaseMatchSource source(&db, o.mapper.min_num_matches);
  report->merge = MergeClusters(source, std::move(global), std::move(clusters), expected, reasons, merge_options,
                                model, progress);
  report->missing = report->merge.missing;
  merge.Finish(std::to_string(report->merge.merges.size()) + " merges, " +
               std::to_string(report->merge.unmerged.size()) + " unmerged, " +
               std::to_string(report->merge.register_remaining.registered.size()) + " resected, " +
               std::to_string(report->merge.track_completion.num_merged) + " cross-cluster points joined, " +
               std::to_string(report->merge.track_completion.num_created) + " triangulated; " +
               std::to_string(report->merge.io.rows_read) + " match rows read" + NoiseFilterSummary(report->merge));
}

void RunIncremental(const PipelineOptions& o, const MatchGraph& graph, Reconstruction* model, PipelineReport* report,
                    const ProgressCallback& progress) {
  Stage stage("jobs", report);
  std::vector<int> all(graph.NumVertices());
  for (size_t v = 0; v < all.size(); ++v) all[v] = static_cast<int>(v);
  const ReconstructionJob job = MakeJob(o, "incremental", ImageIdsOf(graph, all), 0, ResolveThreads(o.num_threads));
  report->jobs = RunReconstructionJobs({job}, 1, progress);
  JobResult& result = report->jobs[0];
  report->num_jobs_reused = result.reused;
  if (!result.models.empty()) *model = std::move(result.models[0]);
  result.models.clear();
  for (image_t id : job.image_ids) {
    auto it = model->images.find(id);
    if (it != model->images.end() && it->second.registered) continue;
    auto why = result.unregistered.find(id);
    report->missing[id] = why != result.unregistered.end() ? why->second : "not in the largest model";
  }
  stage.Finish(result.message);
}

void WriteOutputs(const PipelineOptions& o, const Reconstruction& model, PipelineReport* report) {
  Stage stage("outputs", report);
  const fs::path out(o.output_dir);
  const fs::path sparse = out / "sparse";
  const fs::path tmp = out / "sparse.tmp";
  const fs::path old = out / "sparse.old";
  fs::remove_all(tmp);
  WriteColmapModel(model, tmp.string(), ColmapFormat::kBoth);
  // An earlier sparse/ is moved aside before the new one takes its place, so that some model
  // exists under sparse/ (or sparse.old/) at every instant, even if the process is killed.
  fs::remove_all(old);
  if (fs::exists(sparse)) fs::rename(sparse, old);
  fs::rename(tmp, sparse);
  fs::remove_all(old);
  const fs::path ply_tmp = out / "model.ply.tmp";
  WritePly(model, ply_tmp.string());
  fs::rename(ply_tmp, out / "model.ply");
  stage.Finish("sparse/ (binary + text), model.ply");
}

}  // namespace

void PipelineOptions::Check() const {
  if (output_dir.empty()) throw InputError("--output is required");
  if (image_dir.empty() && database_path.empty()) throw InputError("give --images or --database");
  if (!image_dir.empty() && !fs::is_directory(image_dir)) throw InputError("--images: no folder " + image_dir);
  if (image_dir.empty() && !fs::exists(database_path)) throw InputError("--database: no file " + database_path);
  graph.Check();
  wcds.Check();
  mapper.Check();
  if (!(job_global_ba_growth >= 0)) throw InputError("--job-global-ba-growth must be >= 0 (0: the mapper's)");
  clustering.Check();
  merge.Check();
  gps.Check();
  // Value checks of the pair stages even when a database skips them: a bad flag is an error.
  gps_pair.Check();
  retrieval.Check();
  if (!image_dir.empty()) {
    extraction.Check();
    matching.Check();
  }
}

DatabaseMode PipelineDatabaseMode(const PipelineOptions& o) {
  if (!o.image_dir.empty()) return DatabaseMode::kCreate;
  return o.immutable_database ? DatabaseModeForJobs(DatabasePath(o)) : DatabaseMode::kReadOnly;
}

PipelineReport RunReconstructionPipeline(const PipelineOptions& o, Reconstruction* model,
                                         const ProgressCallback& progress, const JobExecutor& executor) {
  o.Check();
  PSFM_CHECK(model != nullptr);
  Timer total;
  PipelineReport report;
  fs::create_directories(o.output_dir);
  // Without an image folder the database is only read (and never changed).
  Database db(DatabasePath(o), PipelineDatabaseMode(o));
  db.QuickCheck();
  PrepareDatabase(o, &db, &report, progress);
  Stage graph_stage("graph", &report);
  MatchGraphOptions graph_options = o.graph;
  graph_options.num_threads = o.num_threads;
  const MatchGraph graph = LoadMatchGraph(db, graph_options, progress);
  WriteTextFileAtomic((fs::path(o.output_dir) / "match_graph.json").string(), MatchGraphToJson(graph).dump(1));
  graph_stage.Finish(std::to_string(graph.NumVertices()) + " images, " + std::to_string(graph.edges.size()) + " edges");
  report.num_images = graph.NumVertices();
  // Jobs open the database immutable (jobs.h), which does not see what is still in the -wal file.
  if (!db.read_only()) db.Checkpoint();
  *model = Reconstruction();
  if (o.mode == ReconstructMode::kIncremental) {
    PSFM_CHECK_MSG(!executor.plan_only, "JobExecutor::plan_only needs the parallel mode");
    RunIncremental(o, graph, model, &report, progress);
  } else if (executor.plan_only) {
    PlanOnly(o, PlanParallelJobs(o, graph, &report), &report);
    return report;
  } else {
    RunJobsAndMerge(o, db, graph, PlanParallelJobs(o, graph, &report), executor, model, &report, progress);
  }
  if (o.gps.enabled) {
    Stage gps("gps_align", &report);
    report.gps = AlignModelToGps(db.ReadAllImages(), o.gps, o.num_threads, model);
    WriteGpsAlignmentOutputs(report.gps, o.output_dir);
    gps.Finish(report.gps.message, !report.gps.success);
  }
  WriteOutputs(o, *model, &report);
  report.self_calibration = o.mapper.self_calibration.enabled;
  {
    std::map<camera_t, Camera> priors;
    for (const Camera& camera : db.ReadAllCameras()) priors[camera.camera_id] = camera;
    for (const auto& [id, c] : DescribeCalibration(*model, priors, report.merge.frozen_cameras))
      report.intrinsics.push_back(c);
  }
  report.metrics = ComputeModelMetrics(*model, report.num_images, total.ElapsedSeconds());
  report.success = report.metrics.num_registered > 0;
  std::ostringstream s;
  s << report.metrics.num_registered << "/" << report.num_images << " images registered, "
    << report.metrics.num_points3D << " points, " << report.metrics.mean_reprojection_error_px << " px";
  report.message = s.str();
  WriteTextFileAtomic((fs::path(o.output_dir) / "report.json").string(), report.ToJson().dump(2));
  return report;
}

size_t PipelineReport::PeakMemoryBytes() const {
  size_t peak = 0;
  for (const StageRecord& s : stages) peak = std::max(peak, s.peak_memory_bytes);
  return peak;
}

nlohmann::json PipelineReport::ToJson() const {
  nlohmann::json j;
  j["success"] = success;
  j["message"] = message;
  j["peak_memory_bytes"] = PeakMemoryBytes();
  j["peak_memory_mb"] = PeakMemoryBytes() / 1048576.0;
  j["stages"] = nlohmann::json::array();
  for (const StageRecord& s : stages) j["stages"].push_back(StageToJson(s));
  j["table2"] = MetricsToJson(metrics);
  j["wcds"] = {{"size", wcds_size}, {"ratio", wcds_ratio}, {"global_model_images", global_model_images}};
  j["clusters"] = {{"count", cluster_sizes.size()}, {"sizes", cluster_sizes}};
  j["resection_only_images"] = resection_only;
  j["jobs"] = nlohmann::json::array();
  for (const JobResult& r : jobs) j["jobs"].push_back(JobResultToJson(r));
  j["jobs_reused"] = num_jobs_reused;
  if (!merge.merges.empty() || !merge.unmerged.empty() || merge.success) j["merge"] = MergeReportToJson(merge);
  j["missing_images"] = MissingToJson(missing);
  j["gps_alignment"] = gps.ToJson();
  j["warnings"] = warnings;
  j["intrinsics"] = IntrinsicsToJson(self_calibration, intrinsics);
  return j;
}

}  // namespace psfm
