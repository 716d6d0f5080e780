// `psfm reconstruct`: the whole parallel SfM pipeline of the paper (Algorithm 1) from images or
// from an existing database, or (--mode incremental) the plain incremental mapper on all images.
// `--job SPEC.json` runs one reconstruction job of a previous plan (jobs.h): the unit a batch or
// MPI runner distributes.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "core/check.h"
#include "core/thread_pool.h"
#include "georef/gcp.h"
#include "georef/georeference.h"
#include "parallel/pipeline.h"
#include "tools/command.h"
#include "tools/field_flags.h"
#include "tools/executor.h"
#include "tools/gcp_inputs.h"
#include "tools/option_flags.h"
#include "tools/output_guard.h"
#include "tools/report_html.h"
#include "tools/slurm_estimates.h"
#include "core/timer.h"
#include "features/image_reader.h"
#include "parallel/prepare_steps.h"

namespace psfm::cli {
namespace {

namespace fs = std::filesystem;

struct ReconstructCommandOptions {
  PipelineOptions pipeline;
  std::string mode = "parallel";
  std::string gcp_path;
  std::string control_path;
  GeoreferenceOptions georef;  // of the final model, with --gcps
  std::string job_spec_path;
  std::string intrinsics = "auto";
  std::string track_completion = "cross";
  // Every BA of the run (jobs and final): CeresBundleAdjustmentOptions::dense_lapack_min_images.
  int dense_lapack_min_images = CeresBundleAdjustmentOptions().dense_lapack_min_images;
  bool refine_intrinsics = false;  // deprecated alias of --intrinsics refine
  std::string executor = "threads";  // threads, slurm or mpi (tools/executor.h)
  SlurmOptions slurm;
  std::string resume_dir;            // --resume: resubmit an earlier Slurm run's missing elements
  bool merge_only = false;           // the jobs are finished elsewhere: merge them (Slurm merge job)
  std::string slurm_prepare = "slurm";  // with --images: the stages before the jobs as Slurm jobs, or here
  std::string slurm_estimate;        // print one --mem estimate (tools/slurm_estimates.h) and exit
  std::string slurm_step;            // inside a Slurm job: extract, pairs, match or plan (prepare_steps.h)
  int slurm_shard = -1;              // the step's shard (array element)
};

// Every option of the Slurm executor that is not passed on to the merge job.
const std::vector<std::string> kSlurmOnlyOptions = {
    "--executor", "--wait", "--resume", "--merge-only", "--slurm-partition", "--slurm-account", "--slurm-time",
    "--slurm-options", "--slurm-max-running", "--slurm-mem", "--slurm-merge-mem", "--slurm-poll", "--slurm-prepare",
    "--slurm-extract-shards", "--slurm-match-shards", "--slurm-shard-cpus", "--slurm-shard-mem", "--slurm-step",
    "--slurm-shard"};

const OutputFolderKind kReconstructOutput{
    "reconstruct",
    {"database.db", "database.db-wal", "database.db-shm", "database.db-journal", "sparse", "model.ply",
     "match_graph.json", "wcds.json", "clusters.json", "report.json", "report.html", "jobs", "georef", "slurm",
     "shards", "*.tmp"},
    {"report.json", "match_graph.json", "sparse"}};

int RunJobSpec(const std::string& path) {
  RequireInputFile("--job", path);
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open the job spec");
  nlohmann::json spec;
  try {
    in >> spec;
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path + ": " + e.what());
  }
  const JobResult r = RunReconstructionJob(JobFromJson(spec), MakeProgress());
  std::printf("job %s: %s -> %s\n", r.name.c_str(), r.message.c_str(), r.model_dir.c_str());
  return r.success ? 0 : 1;
}

void PrintSummary(const PipelineReport& report) {
  std::printf("%-14s %10s %10s %12s  %s\n", "stage", "time (s)", "CPU (s)", "peak (MiB)", "summary");
  for (const StageRecord& s : report.stages)
    std::printf("%-14s %10.2f %10.2f %12.1f  %s\n", s.name.c_str(), s.time_s, s.cpu_s,
                s.peak_memory_bytes / 1048576.0, s.summary.c_str());
  for (const MergeStep& m : report.merge.merges)
    Verbose("merged " + m.name + ": " + std::to_string(m.num_common_points) + " common points, " +
            std::to_string(m.num_inliers) + " inliers, " + std::to_string(m.rms_error_px) + " px RMS");
  for (const auto& [name, why] : report.merge.unmerged) Warn("not merged: " + name + ": " + why);
  for (const std::string& warning : report.warnings) Warn(warning);
  for (const CameraCalibration& c : report.intrinsics)
    Info("camera " + std::to_string(c.current.camera_id) + ": focal " + std::to_string(c.prior.MeanFocal()) +
         " -> " + std::to_string(c.current.MeanFocal()) + " px, k1 " + std::to_string(c.current.params[kK1]) +
         ", k2 " + std::to_string(c.current.params[kK2]) +
         (c.frozen ? " (left the self-calibration bounds: prior kept)" : c.refined ? " (self-calibrated)" : " (fixed)"));
  for (const auto& [id, why] : report.missing) Verbose("missing image " + std::to_string(id) + ": " + why);
  const ModelMetrics& m = report.metrics;
  std::printf("time %.1f s | peak memory %.0f MiB | registered %zu/%zu | points %zu | mean reprojection error "
              "%.3f px | missing %zu\n",
              m.time_s, report.PeakMemoryBytes() / 1048576.0, m.num_registered, m.num_images, m.num_points3D,
              m.mean_reprojection_error_px, report.missing.size());
  if (report.num_jobs_reused > 0) std::printf("reused %zu finished job(s)\n", report.num_jobs_reused);
}

int Georeference(const ReconstructCommandOptions& o, const GcpList& gcps, const std::vector<std::string>& control,
                 const Reconstruction& model) {
  const GeoreferenceResult result = GeoreferenceWithGcps(model, gcps, control, o.georef);
  for (const auto& w : result.report.warnings) Warn(w);
  if (!result.report.success) {
    std::fprintf(stderr, "psfm reconstruct: geo-referencing failed: %s\n", result.report.message.c_str());
    return 1;
  }
  const std::string dir = (fs::path(o.pipeline.output_dir) / "georef").string();
  WriteGeoreferenceOutputs(dir, result, ColmapFormat::kBinary);
  std::printf("geo-referenced model in %s (check points: %zu, 3D RMSE %.3f m; flagged: %zu check, %zu control)\n",
              dir.c_str(), result.report.check_stats.count, result.report.check_stats.rmse_3d_m,
              result.report.flagged_check_points.size(), result.report.flagged_control_points.size());
  return 0;
}

// --executor slurm: what the submission needs after the planning run (see executor.h).
SlurmPlan MakeSlurmPlan(const ReconstructCommandOptions& o, const PipelineReport& report, const CLI::App& app) {
  const PipelineOptions& p = o.pipeline;
  SlurmPlan plan;
  plan.output_dir = p.output_dir;
  plan.database_path = p.database_path.empty() ? (fs::path(p.output_dir) / "database.db").string() : p.database_path;
  plan.jobs = report.planned_jobs;
  plan.wcds_job_first = report.wcds_job_first;
  plan.merge_threads = ResolveThreads(p.num_threads);
  plan.planning_stages = report.stages;
  std::vector<std::string> skip = kSlurmOnlyOptions;
  for (const char* a : {"--images", "--database", "--threads"}) skip.push_back(a);
  plan.merge_arguments = ParsedArguments(app, skip);
  for (const std::string& a : {std::string("--database"), plan.database_path, std::string("--threads"),
                               std::to_string(plan.merge_threads), std::string("--merge-only")})
    plan.merge_arguments.push_back(a);
  return plan;
}

std::string DatabasePathOf(const PipelineOptions& p) {
  return p.database_path.empty() ? (fs::path(p.output_dir) / "database.db").string() : p.database_path;
}

// --executor slurm with --images: what the steps before the jobs need (executor.h).
SlurmPrepPlan MakePrepPlan(const ReconstructCommandOptions& o, const CLI::App& app) {
  const PipelineOptions& p = o.pipeline;
  SlurmPrepPlan plan;
  plan.output_dir = p.output_dir;
  plan.database_path = DatabasePathOf(p);
  plan.image_names = ListImageFiles(p.image_dir);
  if (plan.image_names.empty()) throw InputError("--images " + p.image_dir + ": no files");
  std::vector<std::string> skip = {"--executor", "--wait", "--resume", "--threads", "--merge-only",
                                   "--slurm-step", "--slurm-shard", "--slurm-poll"};
  plan.step_arguments = ParsedArguments(app, skip);
  for (const char* a : {"--executor", "slurm"}) plan.step_arguments.push_back(a);
  plan.step_threads = ResolveThreads(p.num_threads);
  const SiftOptions& sift = p.extraction.sift;
  plan.max_features = sift.max_num_features * std::max(1, sift.max_num_orientations);
  plan.max_images_per_block = p.matching.max_images_per_block;
  for (const std::string& name : plan.image_names) {  // the first decodable image, as SIFT sees it
    const std::optional<GrayImage> image = ReadGrayImage((fs::path(p.image_dir) / name).string());
    if (!image) continue;
    const double side = std::max(image->width, image->height);
    const double scale = side > sift.max_image_size ? sift.max_image_size / side : 1.0;
    plan.sample_pixels = static_cast<int>(image->width * scale * image->height * scale);
    break;
  }
  const size_t n = plan.image_names.size();
  size_t pairs = n * std::min<size_t>(n - 1, static_cast<size_t>(p.retrieval.top_k)) / 2;
  if (p.gps_pairs) pairs += n * std::min<size_t>(n - 1, static_cast<size_t>(p.gps_pair.num_neighbors)) / 2;
  plan.expected_pairs = std::min(pairs, n * (n - 1) / 2);
  return plan;
}

// Says how a cluster run (PipelineOptions::immutable_database) opens the database it only reads:
// immutable, or (a -wal file still holds content) read-only through SQLite's WAL, with a warning.
void ReportDatabaseMode(const PipelineOptions& p) {
  if (!p.image_dir.empty() || !p.immutable_database) return;
  const std::string path = p.database_path.empty() ? (fs::path(p.output_dir) / "database.db").string() : p.database_path;
  if (PipelineDatabaseMode(p) == DatabaseMode::kImmutable)
    Info("database " + path + ": read only, with SQLite's immutable=1 (no locks, no -wal/-shm files)");
  else
    Warn("database " + path + ": its -wal file holds content no writer checkpointed; read through SQLite's WAL "
         "(creates -shm, needs a local file system); checkpoint it (open it once read-write) for immutable reads");
}

// A test hook: PSFM_TEST_FAIL_SHARD=<element> (e.g. match_00001) makes that element fail
// before it writes anything, as a node failure would.
void TestFault(const std::string& element) {
  const char* fail = std::getenv("PSFM_TEST_FAIL_SHARD");
  if (fail != nullptr && element == fail) throw InputError(element + ": failed on purpose (PSFM_TEST_FAIL_SHARD)");
}

std::string ElementName(const char* kind, int shard) {
  char name[32];
  std::snprintf(name, sizeof(name), "%s_%05d", kind, shard);
  return name;
}

// Inside a Slurm job: one step of the stages before the jobs (--slurm-step, executor.h).
int RunSlurmStep(ReconstructCommandOptions& o, const CLI::App& app) {
  PipelineOptions& p = o.pipeline;
  const std::string& step = o.slurm_step;
  const SlurmPrepLayout layout = LoadPrepLayout(p.output_dir);
  const std::string db_path = DatabasePathOf(p);
  if (step == "extract" || step == "match") {
    const size_t shards = step == "extract" ? layout.extract_shards : layout.match_shards;
    if (o.slurm_shard < 0 || static_cast<size_t>(o.slurm_shard) >= shards)
      throw InputError("--slurm-shard must be in [0, " + std::to_string(shards) + ")");
    const size_t shard = static_cast<size_t>(o.slurm_shard);
    const std::string path = step == "extract" ? ExtractShardPath(p.output_dir, shard) : MatchShardPath(p.output_dir, shard);
    if (fs::exists(path)) {
      std::printf("%s: already done (%s)\n", ElementName(step.c_str(), o.slurm_shard).c_str(), path.c_str());
      return 0;
    }
    TestFault(ElementName(step.c_str(), o.slurm_shard));
    ShardInfo info;
    size_t count = 0;
    if (step == "extract") {
      const auto [begin, end] = ShardSlice(layout.image_names.size(), shards, shard);
      const std::vector<std::string> names(layout.image_names.begin() + begin, layout.image_names.begin() + end);
      info = RunExtractShard(p, names, shard, MakeProgress());
      count = names.size();
    } else {
      const Database db(db_path, DatabaseModeForJobs(db_path));
      const ImagePairList all = ReadSortedPairs(p.output_dir, db);
      const auto [begin, end] = ShardSlice(all.size(), shards, shard);
      info = RunMatchShard(p, db, ImagePairList(all.begin() + begin, all.begin() + end), shard, MakeProgress());
      count = end - begin;
    }
    std::printf("%s: %zu %s in %.1f s, peak %.0f MiB -> %s\n", ElementName(step.c_str(), o.slurm_shard).c_str(), count,
                step == "extract" ? "images" : "pairs", info.seconds, info.peak_memory_bytes / 1048576.0, path.c_str());
    return 0;
  }
  if (step == "pairs") {
    if (fs::exists(PairsPath(p.output_dir))) {
      std::printf("pairs: already done (%s)\n", PairsPath(p.output_dir).c_str());
      return 0;
    }
    std::vector<StageRecord> stages;
    std::vector<std::string> warnings;
    {
      // The only writer of the database at this time (afterok chain); exclusive locking keeps
      // SQLite's WAL index in this process, so this works on a network file system.
      Database db(db_path, DatabaseMode::kExclusive);
      stages.push_back(GatherExtractShards(p, &db, layout.extract_shards, &warnings));
      std::printf("extract: %s\n", stages.back().summary.c_str());
      db.Checkpoint();
    }
    const Database db(db_path, DatabaseModeForJobs(db_path));
    const Timer timer;
    ResetPeakMemory();
    StageRecord pairs;
    pairs.name = "pairs";
    const ImagePairList selected = SelectPipelinePairs(p, db, MakeProgress(), &pairs.summary);
    pairs.time_s = timer.ElapsedSeconds();
    pairs.peak_memory_bytes = PeakMemoryBytes();
    stages.push_back(pairs);
    for (const std::string& w : warnings) Warn(w);
    SaveStepStages(p.output_dir, stages);
    const std::string tmp = PairsPath(p.output_dir) + ".tmp";
    WriteImagePairsFile(tmp, selected, db);
    fs::rename(tmp, PairsPath(p.output_dir));
    std::printf("pairs: %s -> %s\n", pairs.summary.c_str(), PairsPath(p.output_dir).c_str());
    return 0;
  }
  if (step != "plan") throw InputError("--slurm-step must be extract, pairs, match or plan, not '" + step + "'");
  std::vector<StageRecord> stages = LoadStepStages(p.output_dir);
  {
    Database db(db_path, DatabaseMode::kExclusive);
    stages.push_back(GatherMatchShards(p, &db, layout.match_shards));
    std::printf("match: %s\n", stages.back().summary.c_str());
    db.Checkpoint();
  }
  SaveStepStages(p.output_dir, stages);
  // Graph, WCDS and clusters as where psfm was called, from the database just completed.
  p.image_dir.clear();
  p.database_path = db_path;
  Reconstruction model;
  JobExecutor executor;
  executor.plan_only = true;
  ReportDatabaseMode(p);
  PipelineReport report = RunReconstructionPipeline(p, &model, MakeProgress(), executor);
  for (StageRecord& stage : report.stages)
    for (const StageRecord& done : stages)
      if (stage.skipped && stage.name == done.name) stage = done;
  SlurmOptions slurm = o.slurm;
  slurm.wait = false;  // the submitting run waits, if asked to
  return SubmitToSlurm(MakeSlurmPlan(o, report, app), slurm);
}

int Run(ReconstructCommandOptions& o, const CLI::App& app, const JobExecutor::RunJobs& run_jobs = {}) {
  if (!o.job_spec_path.empty()) return RunJobSpec(o.job_spec_path);
  if (o.merge_only) {  // the database is only read: no extraction or matching
    o.pipeline.image_dir.clear();
    if (o.pipeline.database_path.empty())
      o.pipeline.database_path = (fs::path(o.pipeline.output_dir) / "database.db").string();
  }
  if (o.executor != "threads" && o.mode != "parallel")
    throw InputError("--executor " + o.executor + " needs --mode parallel");
  if (o.executor == "slurm" && !o.merge_only) RequireSlurmCommands();
  // Job contract: a run on a given database (every executor: Slurm planning, plan step and merge
  // job, MPI's rank 0, and the threaded run) reads it as the jobs do, immutable
  // (PipelineOptions::immutable_database), so no -wal/-shm file appears beside the user's input.
  o.pipeline.immutable_database = true;
  if (o.mode == "parallel") o.pipeline.mode = ReconstructMode::kParallel;
  else if (o.mode == "incremental") o.pipeline.mode = ReconstructMode::kIncremental;
  else throw InputError("--mode must be parallel or incremental, not '" + o.mode + "'");
  if (o.track_completion != "cross" && o.track_completion != "all" && o.track_completion != "off")
    throw InputError("--track-completion must be cross, all or off, not '" + o.track_completion + "'");
  o.pipeline.merge.track_completion.enabled = o.track_completion != "off";
  o.pipeline.merge.track_completion.cross_model_pairs_only = o.track_completion == "cross";
  if (o.dense_lapack_min_images < 0) throw InputError("--dense-lapack-min-images must be >= 0 (0: never)");
  o.pipeline.mapper.ba.ceres.dense_lapack_min_images = o.dense_lapack_min_images;
  o.pipeline.merge.ba.ceres.dense_lapack_min_images = o.dense_lapack_min_images;
  if (o.refine_intrinsics) o.intrinsics = "refine";
  if (o.intrinsics != "auto" && o.intrinsics != "fixed" && o.intrinsics != "refine")
    throw InputError("--intrinsics must be auto, fixed or refine, not '" + o.intrinsics + "'");
  o.pipeline.mapper.self_calibration.enabled =
      o.intrinsics == "refine" || (o.intrinsics == "auto" && o.pipeline.extraction.camera_file.empty());
  if (!o.control_path.empty() && o.gcp_path.empty()) throw InputError("--control needs --gcps");
  if (!o.slurm_step.empty()) return RunSlurmStep(o, app);
  // Every input is read or checked, and the output folder claimed, before the first stage.
  PipelineOptions& p = o.pipeline;
  p.Check();
  if (!p.image_dir.empty()) RequireInputFolder("--images", p.image_dir);
  if (!p.database_path.empty() && (p.image_dir.empty() || fs::exists(p.database_path)))
    RequireInputFile("--database", p.database_path);
  if (!p.extraction.camera_file.empty()) RequireInputFile("--camera", p.extraction.camera_file);
  GcpInputs gcp_inputs = ReadGcpInputs(o.gcp_path, o.control_path);
  const GcpList& gcps = gcp_inputs.gcps;
  std::vector<std::string>& control = gcp_inputs.control;
  if (o.control_path.empty())  // without --control every GCP is a control point
    for (const auto& point : gcps.points) control.push_back(point.name);
  std::vector<std::string> user_inputs = {p.image_dir, p.extraction.camera_file, o.gcp_path, o.control_path};
  const fs::path own_db = fs::weakly_canonical(fs::absolute(fs::path(p.output_dir) / "database.db"));
  if (!p.database_path.empty() && fs::weakly_canonical(fs::absolute(p.database_path)) != own_db)
    user_inputs.push_back(p.database_path);
  CheckOutputFolder("--output", p.output_dir, kReconstructOutput, user_inputs);
  MarkOutputFolder(p.output_dir, kReconstructOutput);
  if (o.executor == "slurm" && !o.merge_only && !p.image_dir.empty() && o.slurm_prepare == "slurm")
    return SubmitPreparationToSlurm(MakePrepPlan(o, app), o.slurm);
  Reconstruction model;
  JobExecutor executor;
  executor.run_jobs = o.merge_only ? FinishedJobsOnly() : run_jobs;
  executor.plan_only = o.executor == "slurm" && !o.merge_only;
  ReportDatabaseMode(o.pipeline);
  const PipelineReport report = RunReconstructionPipeline(o.pipeline, &model, MakeProgress(), executor);
  if (executor.plan_only) return SubmitToSlurm(MakeSlurmPlan(o, report, app), o.slurm);
  PrintSummary(report);
  if (!report.success) {
    std::fprintf(stderr, "psfm reconstruct: no model could be reconstructed\n");
    return 1;
  }
  if (o.merge_only) {  // the stages that ran before the jobs, where psfm was called
    nlohmann::json json = report.ToJson();
    AddPlanningStages(p.output_dir, &json);
    WriteTextFileAtomic((fs::path(p.output_dir) / "report.json").string(), json.dump(2));
  }
  const int rc = o.gcp_path.empty() ? 0 : Georeference(o, gcps, control, model);
  report::ReportInputs inputs = report::LoadReportInputs(o.pipeline.output_dir);
  Info("report: " + report::WriteReportHtml(o.pipeline.output_dir, inputs));
  return rc;
}

void AddExecutorOptions(CLI::App& app, ReconstructCommandOptions* o) {
  app.add_option("--executor", o->executor,
                 "Where the reconstruction jobs run: threads (this process), slurm (one job array + a merge job "
                 "with afterok, on a shared file system; with --images the stages before the jobs are Slurm jobs "
                 "too, see --slurm-prepare), mpi (under mpirun: rank 0 plans and merges, the other ranks run the "
                 "jobs)")
      ->check(CLI::IsMember({"threads", "slurm", "mpi"}));
  AddFieldFlags(app, &o->slurm, SlurmWaitFieldFlags());
  app.add_option("--resume", o->resume_dir,
                 "slurm: resubmit the elements of the earlier run in this output folder that have no finished "
                 "job, and the merge (or only --wait if it is still under way); none: plan and submit a new run");
  app.add_flag("--merge-only", o->merge_only,
               "Only merge finished jobs (jobs/<name>/job.json of the planned specs; any missing one: exit "
               "without merging); the Slurm merge job runs this, with the database read only");
  AddFieldFlags(app, &o->slurm, SlurmJobFieldFlags());
  app.add_option("--slurm-prepare", o->slurm_prepare,
                 "slurm with --images: where extraction, pairs, matching, graph, WCDS and clusters run: slurm "
                 "(extraction and matching as job arrays over shards, pairs and the plan as single jobs, afterok "
                 "chain) or here (in this process, then only the jobs and the merge go to Slurm)")
      ->check(CLI::IsMember({"slurm", "here"}))
      ->capture_default_str();
  AddFieldFlags(app, &o->slurm, SlurmShardFieldFlags());
  app.add_option("--slurm-estimate", o->slurm_estimate,
                 "internal: print the --mem (MiB) psfm asks for one element, e.g. extract:PIXELS:THREADS "
                 "(bench/slurm_memory_estimates.sh)")
      ->group("");
  app.add_option("--slurm-step", o->slurm_step, "internal: run one step of the Slurm preparation")->group("");
  app.add_option("--slurm-shard", o->slurm_shard, "internal: the step's shard")->group("");
}

std::vector<std::pair<std::string, std::string>> ReconstructFlags() {
  return JoinFlagNames({FieldFlagNames<PipelineOptions>(PipelineInputFieldFlags()),
                        FieldFlagNames<ExtractionOptions>(ExtractionFieldFlags()),
                        FieldFlagNames<NormalizedCutOptions>(ClusteringFieldFlags()),
                        FieldFlagNames<WcdsOptions>(WcdsFieldFlags()),
                        FieldFlagNames<MatchGraphOptions>(MatchGraphFieldFlags()),
                        FieldFlagNames<RetrievalOptions>(RetrievalFieldFlags()),
                        FieldFlagNames<PipelineOptions>(PipelineSeedFieldFlags()),
                        FieldFlagNames<PipelineOptions>(PipelineCalibrationFieldFlags()),
                        FieldFlagNames<GeoreferenceOptions>(GcpImageSizeFieldFlags())});
}

const RegisterCommand kRegister({"reconstruct", "Parallel SfM (WCDS + clusters + merging) from images or a database",
                                 [](CLI::App& app) {
  auto o = std::make_shared<ReconstructCommandOptions>();
  PipelineOptions& p = o->pipeline;
  AddFieldFlags(app, &p, PipelineInputFieldFlags());
  AddFieldFlags(app, &p.extraction, ExtractionFieldFlags());
  app.add_option("--mode", o->mode, "parallel (WCDS + clusters + merging) or incremental (one mapper on all images)")
      ->check(CLI::IsMember({"parallel", "incremental"}));
  AddFieldFlags(app, &p.clustering, ClusteringFieldFlags());
  AddFieldFlags(app, &p.wcds, WcdsFieldFlags());
  AddFieldFlags(app, &p.graph, MatchGraphFieldFlags());
  AddFieldFlags(app, &p.retrieval, RetrievalFieldFlags());
  AddThreadsOption(app, &p.num_threads, "parallel jobs, and threads of single-job stages");
  AddFieldFlags(app, &p, PipelineSeedFieldFlags());
  app.add_option("--track-completion", o->track_completion,
                 "After merging, before the final BA: cross = join, extend and triangulate tracks over the matches "
                 "between images no cluster registered together; all = over every verified pair; off = none")
      ->check(CLI::IsMember({"cross", "all", "off"}))
      ->capture_default_str();
  app.add_option("--dense-lapack-min-images", o->dense_lapack_min_images,
                 "BAs solved by dense Schur with at least this many variable images factor the camera matrix with "
                 "LAPACK (OpenBLAS, --threads threads) instead of Eigen (one thread), and with LAPACK dense Schur is "
                 "chosen from camera covisibility 0.1 instead of 0.2; 0: always Eigen")
      ->capture_default_str();
  app.add_option("--intrinsics", o->intrinsics,
                 "auto: self-calibrate when no --camera is given, else keep the camera file's intrinsics fixed "
                 "(the paper); fixed: never refine (EXIF focal, no distortion without --camera); refine: "
                 "self-calibrate also from a --camera. Self-calibration refines one focal length, k1 and k2 in "
                 "global BAs once a model has 8 images, within bounds (focal within 1.5x the prior, |k1|, |k2| "
                 "<= 0.5, distortion monotonic; a camera leaving them is reset to its prior and fixed); in "
                 "parallel mode on the WCDS model first (grown to 16 images by its strongest match-graph edges "
                 "when smaller), whose intrinsics every cluster job then uses fixed, and again in the final BA")
      ->check(CLI::IsMember({"auto", "fixed", "refine"}))
      ->capture_default_str();
  app.add_flag("--refine-intrinsics", o->refine_intrinsics, "Same as --intrinsics refine (deprecated)");
  AddFieldFlags(app, &p, PipelineCalibrationFieldFlags());
  app.add_flag("--no-gps", [&p](int64_t) { p.gps_pairs = false; p.gps.enabled = false; },
               "Ignore EXIF GPS: retrieval pairs only, model left in its own frame (default: GPS neighbours added "
               "to the pairs and the model aligned to the GPS in a local UTM frame, offset.txt)");
  app.add_option("--gcps", o->gcp_path, "GCP file (gcp_list.txt); geo-references the final model into <output>/georef; none: no geo-referencing");
  app.add_option("--control", o->control_path, "Names of the control points, one per line (others are check points); none: all GCPs are control points");
  AddFieldFlags(app, &o->georef, GcpImageSizeFieldFlags());
  app.add_option("--job", o->job_spec_path, "Run one job spec (jobs/<name>.spec.json) and exit, for batch/MPI runners; none: the whole pipeline");
  AddExecutorOptions(app, o.get());
  return [o, &app]() {
    if (!o->slurm_estimate.empty()) return std::printf("%d\n", EstimateFromSpec(o->slurm_estimate)) < 0 ? 1 : 0;
    if (!o->resume_dir.empty()) {
      if (o->executor != "slurm") throw InputError("--resume needs --executor slurm");
      RequireInputFolder("--resume", o->resume_dir);
      RequireSlurmCommands();
      return ResumeSlurm(o->resume_dir, o->slurm);
    }
    if (o->job_spec_path.empty() && o->pipeline.output_dir.empty()) throw InputError("--output is required");
    if (o->executor == "mpi" && o->job_spec_path.empty())
      return RunWithMpi(o->pipeline.num_threads,
                        [&](const JobExecutor::RunJobs& run_jobs) { return Run(*o, app, run_jobs); });
    return Run(*o, app);
  };
}, ReconstructFlags()});

}  // namespace
}  // namespace psfm::cli
