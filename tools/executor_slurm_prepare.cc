// --executor slurm with --images: the stages before the jobs as Slurm jobs (see executor.h):
//   slurm/images.list        the sorted image names; extraction shard i is a slice of it
//   slurm/prep.json          shard counts, resources, the steps' arguments
//   slurm/extract.sbatch     the extraction array; pairs.sbatch; match.sbatch (array); plan.sbatch
//   slurm/prep_submissions.json  every submission of these steps: Slurm ids per element
//   slurm/state/             extract_NNNNN / pairs / match_NNNNN / plan .running|.done|.failed
//   shards/                  extract/NNNNN.shard, pairs.txt, match/NNNNN.shard, stages.json
// The plan step submits the jobs array and the merge (executor_slurm.cc), from inside Slurm.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <thread>

#include "parallel/prepare_steps.h"
#include "parallel/run_report.h"
#include "tools/command.h"
#include "tools/executor.h"
#include "tools/slurm_internal.h"

namespace psfm::cli {

using namespace slurm_internal;

namespace {

std::string ShardName(const char* kind, size_t i) {
  char name[32];
  std::snprintf(name, sizeof(name), "%s_%05zu", kind, i);
  return name;
}

struct PrepState {
  SlurmPrepLayout layout;
  int extract_cpus = 1, extract_mem = kMinMemMiB, match_cpus = 1, match_mem = kMinMemMiB;
  int step_cpus = 1, step_mem = kMinMemMiB;
};

PrepState LoadPrepState(const SlurmFolder& f) {
  const nlohmann::json j = ReadJson(f.dir / "prep.json");
  PrepState s;
  s.layout = LoadPrepLayout(f.out.string());
  try {
    s.extract_cpus = j.at("extract_cpus");
    s.extract_mem = j.at("extract_mem_mib");
    s.match_cpus = j.at("match_cpus");
    s.match_mem = j.at("match_mem_mib");
    s.step_cpus = j.at("step_cpus");
    s.step_mem = j.at("step_mem_mib");
  } catch (const nlohmann::json::exception& e) {
    throw InputError((f.dir / "prep.json").string() + ": " + e.what());
  }
  return s;
}

// One element of the preparation: its marker name, its done test and where it runs.
struct PrepElement {
  std::string name;   // extract_00003, pairs, match_00001, plan
  std::string stage;  // extract, pairs, match, plan
  fs::path result;    // exists when done (the plan: state/plan.done)
};

std::vector<PrepElement> Elements(const SlurmFolder& f, const SlurmPrepLayout& layout) {
  std::vector<PrepElement> e;
  for (size_t i = 0; i < layout.extract_shards; ++i)
    e.push_back({ShardName("extract", i), "extract", ExtractShardPath(f.out.string(), i)});
  e.push_back({"pairs", "pairs", PairsPath(f.out.string())});
  for (size_t i = 0; i < layout.match_shards; ++i)
    e.push_back({ShardName("match", i), "match", MatchShardPath(f.out.string(), i)});
  e.push_back({"plan", "plan", f.state / "plan.done"});
  return e;
}

void WritePrepScripts(const SlurmFolder& f, const PrepState& s, const std::vector<std::string>& step_args,
                      int step_threads, const SlurmOptions& o) {
  const std::string psfm = fs::canonical("/proc/self/exe").string();
  const std::string cwd = fs::current_path().string();
  std::string call = Quote(psfm) + " reconstruct";
  for (const std::string& a : step_args) call += " " + Quote(a);
  const std::string shards = (f.out / "shards").string();
  auto header = [&](const std::string& job, const std::string& log, int cpus, int mem, const std::string& what) {
    std::ostringstream h;
    h << "#!/bin/bash\n"
      << what << "# Written by `psfm reconstruct --executor slurm` for " << f.out.string() << ".\n"
      << "# A step reads the database only, or (pairs, plan) is its only writer; a result exists only\n"
      << "# complete (temporary name + rename), and a step whose result exists does nothing.\n"
      << "# Resubmit what is missing: psfm reconstruct --executor slurm --resume " << f.out.string() << "\n"
      << "#SBATCH --job-name=" << job << "\n"
      << "#SBATCH --output=" << (f.logs / log).string() << "\n"
      << "#SBATCH --chdir=" << cwd << "\n"
      << "#SBATCH --ntasks=1\n"
      << "#SBATCH --cpus-per-task=" << cpus << "\n"
      << "#SBATCH --mem=" << mem << "M\n"
      << CommonDirectives(o) << "set -u\n";
    return h.str();
  };
  const std::string element_shard = "shard=$(printf %05d \"$SLURM_ARRAY_TASK_ID\")\n";
  std::string extract =
      header("psfm-extract", "extract-%A_%a.log", s.extract_cpus, s.extract_mem,
             "# Feature extraction as a job array: element i describes slice i of images.list (" +
                 std::to_string(s.layout.image_names.size()) + " images, " +
                 std::to_string(s.layout.extract_shards) + " shards)\n# into shards/extract/<i>.shard.\n") +
      element_shard +
      MarkedRun("\"extract_$shard\"",
                call + " --threads " + std::to_string(s.extract_cpus) +
                    " --slurm-step extract --slurm-shard \"$SLURM_ARRAY_TASK_ID\"",
                "[ -f " + Quote(shards) + "/extract/\"$shard\".shard ]", f.state);
  std::string pairs =
      header("psfm-pairs", "pairs-%j.log", s.step_cpus, s.step_mem,
             "# Imports the extraction shards into the database (name order: the ids of a threaded run),\n"
             "# then selects the pairs (vocabulary tree + GPS neighbours) into shards/pairs.txt.\n") +
      MarkedRun("pairs", call + " --threads " + std::to_string(step_threads) + " --slurm-step pairs",
                "[ -f " + Quote(PairsPath(f.out.string())) + " ]", f.state);
  std::string match =
      header("psfm-match", "match-%A_%a.log", s.match_cpus, s.match_mem,
             "# Matching + geometric verification as a job array: element i takes slice i of the sorted\n"
             "# pairs (" + std::to_string(s.layout.match_shards) +
                 " shards), reads the database only, writes shards/match/<i>.shard.\n") +
      element_shard +
      MarkedRun("\"match_$shard\"",
                call + " --threads " + std::to_string(s.match_cpus) +
                    " --slurm-step match --slurm-shard \"$SLURM_ARRAY_TASK_ID\"",
                "[ -f " + Quote(shards) + "/match/\"$shard\".shard ]", f.state);
  std::string plan =
      header("psfm-plan", "plan-%j.log", s.step_cpus, s.step_mem,
             "# Imports the match shards into the database, builds the match graph, the WCDS and the\n"
             "# clusters, and submits the reconstruction jobs (jobs.sbatch) and the merge (merge.sbatch).\n") +
      MarkedRun("plan", call + " --threads " + std::to_string(step_threads) + " --slurm-step plan", "[ $rc -eq 0 ]",
                f.state);
  for (const auto& [name, text] : {std::pair<std::string, std::string>{"extract.sbatch", extract},
                                   {"pairs.sbatch", pairs}, {"match.sbatch", match}, {"plan.sbatch", plan}}) {
    WriteTextFileAtomic((f.dir / name).string(), text);
    fs::permissions(f.dir / name, fs::perms::owner_exec, fs::perm_options::add);
  }
}

struct PrepSubmission {
  std::map<std::string, std::string> element_ids;  // element name -> Slurm id (123_4 or 125)
  std::vector<std::string> job_ids;
};

std::optional<PrepSubmission> LastPrepSubmission(const SlurmFolder& f) {
  if (!fs::exists(f.dir / "prep_submissions.json")) return std::nullopt;
  const nlohmann::json all = ReadJson(f.dir / "prep_submissions.json");
  if (!all.is_array() || all.empty()) return std::nullopt;
  PrepSubmission s;
  for (const auto& [name, id] : all.back().at("elements").items()) s.element_ids[name] = id.get<std::string>();
  s.job_ids = all.back().at("jobs").get<std::vector<std::string>>();
  return s;
}

// Per stage: done / running / queued / failed elements, from the results, the markers and the queue.
struct StageCount {
  size_t total = 0, done = 0, running = 0, queued = 0;
  std::vector<std::string> failed;
  size_t never = 0;  // waiting on a failed element: will never run
};
struct PrepProgress {
  std::map<std::string, StageCount> stages;
  std::vector<std::string> blocked;  // Slurm ids waiting on a failed element (never run)
  bool plan_done = false;
  size_t Active() const {
    size_t n = 0;
    for (const auto& [name, c] : stages) n += c.running + c.queued;
    return n;
  }
  std::vector<std::string> Failed() const {
    std::vector<std::string> all;
    for (const char* stage : {"extract", "pairs", "match", "plan"}) {
      auto it = stages.find(stage);
      if (it != stages.end()) all.insert(all.end(), it->second.failed.begin(), it->second.failed.end());
    }
    return all;
  }
  std::string Line() const {
    std::ostringstream s;
    s << "slurm:";
    for (const char* stage : {"extract", "pairs", "match", "plan"}) {
      const StageCount& c = stages.at(stage);
      s << (stage[0] == 'e' ? " " : " | ") << stage << " ";
      if (c.total > 1) {
        s << c.done << "/" << c.total << " done";
        if (c.running) s << ", " << c.running << " running";
        if (c.queued) s << ", " << c.queued << " queued";
        if (!c.failed.empty()) s << ", " << c.failed.size() << " failed";
        if (c.never) s << ", " << c.never << " never (after a failed one)";
      } else {
        s << (c.done ? "done" : !c.failed.empty() ? "failed" : c.never ? "never" : c.running ? "running" : "queued");
      }
    }
    return s.str();
  }
};

PrepProgress LookPrep(const SlurmFolder& f, const SlurmPrepLayout& layout, const PrepSubmission& sub) {
  const auto queue = QueueState(sub.job_ids);
  PrepProgress p;
  // A step after a failed one waits forever: Slurm marks only the direct dependents
  // DependencyNeverSatisfied, the later ones stay pending on "Dependency".
  bool upstream_failed = false;
  std::string stage;
  for (const PrepElement& e : Elements(f, layout)) {
    if (e.stage != stage) {
      if (!stage.empty()) upstream_failed = upstream_failed || !p.stages[stage].failed.empty() || p.stages[stage].never;
      stage = e.stage;
    }
    StageCount& c = p.stages[e.stage];
    ++c.total;
    if (fs::exists(e.result)) {
      ++c.done;
      if (e.stage == "plan") p.plan_done = true;
      continue;
    }
    auto id = sub.element_ids.find(e.name);
    auto q = id == sub.element_ids.end() ? queue.end() : queue.find(id->second);
    if (fs::exists(f.state / (e.name + ".failed")) || q == queue.end()) c.failed.push_back(e.name);
    else if (q->second.second == "DependencyNeverSatisfied" || (upstream_failed && q->second.first == "PD"))
      ++c.never, p.blocked.push_back(q->first);
    else if (q->second.first == "PD") ++c.queued;
    else ++c.running;
  }
  return p;
}

// --wait on the preparation, then on the jobs and the merge the plan step submitted.
int WaitPrep(const SlurmFolder& f, const SlurmPrepLayout& layout, const PrepSubmission& sub, const SlurmOptions& o) {
  std::string last;
  for (;;) {
    PrepProgress p;
    try {
      p = LookPrep(f, layout, sub);
    } catch (const SqueueError& e) {
      Warn(e.what());
      std::this_thread::sleep_for(std::chrono::duration<double>(o.poll_s));
      continue;
    }
    const std::string line = p.Line();
    if (line != last) std::printf("%s\n", line.c_str()), std::fflush(stdout), last = line;
    if (p.plan_done) break;
    const std::vector<std::string> failed = p.Failed();
    // Over when an element failed and nothing that could still succeed is in the queue (the
    // steps after a failed one wait forever: DependencyNeverSatisfied counts as failed).
    if (!failed.empty() && p.Active() == 0) {
      std::fprintf(stderr,
                   "psfm reconstruct: element(s) failed: %s; the stages after them do not run (no partial results "
                   "are imported)\nresume: psfm reconstruct --executor slurm --resume %s [--wait]\n",
                   Join(failed, ", ").c_str(), f.out.string().c_str());
      return 1;
    }
    std::this_thread::sleep_for(std::chrono::duration<double>(o.poll_s));
  }
  const StoredPlan plan = LoadPlan(f);
  const std::optional<Submission> jobs = LastSubmission(f);
  if (!jobs) throw InputError((f.dir / "submissions.json").string() + ": the plan step submitted no jobs");
  std::printf("slurm: the plan step submitted %zu jobs (array%s %s) and the merge (job %s)\n", plan.jobs.size(),
              jobs->array_ids.size() > 1 ? "s" : "", Join(jobs->array_ids, ", ").c_str(), jobs->merge_id.c_str());
  return Wait(f, plan, *jobs, o);
}

void PrintPrepFollow(const SlurmFolder& f, const PrepSubmission& sub) {
  std::printf("follow: squeue -j %s   (logs: %s; the plan job then submits the jobs array and the merge)\n",
              Join(sub.job_ids, ",").c_str(), f.logs.string().c_str());
  std::printf("wait:   psfm reconstruct --executor slurm --resume %s --wait   (also resubmits failed elements)\n",
              f.out.string().c_str());
}

// Submits every element without a result, each stage afterok on the one before.
PrepSubmission SubmitPrep(const SlurmFolder& f, const PrepState& s, const SlurmOptions& o) {
  const std::string out = f.out.string();
  const bool pairs_done = fs::exists(PairsPath(out));
  std::vector<size_t> extract_missing, match_missing;
  if (!pairs_done)  // the pairs step imported every extraction shard
    for (size_t i = 0; i < s.layout.extract_shards; ++i)
      if (!fs::exists(ExtractShardPath(out, i))) extract_missing.push_back(i);
  for (size_t i = 0; i < s.layout.match_shards; ++i) {
    if (!pairs_done) fs::remove(MatchShardPath(out, i));  // made from other pairs: redone
    if (!fs::exists(MatchShardPath(out, i))) match_missing.push_back(i);
  }
  fs::create_directories(f.state);
  fs::create_directories(f.logs);
  auto clear = [&](const std::string& name) {
    for (const char* ext : {".failed", ".running", ".done"}) fs::remove(f.state / (name + ext));
  };
  for (size_t i : extract_missing) clear(ShardName("extract", i));
  for (size_t i : match_missing) clear(ShardName("match", i));
  if (!pairs_done) clear("pairs");
  clear("plan");
  PrepSubmission sub;
  const std::string throttle = o.max_running > 0 ? "%" + std::to_string(o.max_running) : "";
  std::string after;
  auto dependency = [&]() { return after.empty() ? std::vector<std::string>{} : std::vector<std::string>{"--dependency=afterok:" + after}; };
  if (!extract_missing.empty()) {
    std::vector<std::string> args = {"--array=" + IndexRanges(extract_missing) + throttle};
    after = SubmitBatch(args, f.dir / "extract.sbatch");
    for (size_t i : extract_missing) sub.element_ids[ShardName("extract", i)] = after + "_" + std::to_string(i);
    sub.job_ids.push_back(after);
  }
  if (!pairs_done) {
    after = SubmitBatch(dependency(), f.dir / "pairs.sbatch");
    sub.element_ids["pairs"] = after;
    sub.job_ids.push_back(after);
  }
  if (!match_missing.empty()) {
    std::vector<std::string> args = dependency();
    args.push_back("--array=" + IndexRanges(match_missing) + throttle);
    after = SubmitBatch(args, f.dir / "match.sbatch");
    for (size_t i : match_missing) sub.element_ids[ShardName("match", i)] = after + "_" + std::to_string(i);
    sub.job_ids.push_back(after);
  }
  after = SubmitBatch(dependency(), f.dir / "plan.sbatch");
  sub.element_ids["plan"] = after;
  sub.job_ids.push_back(after);
  nlohmann::json all = fs::exists(f.dir / "prep_submissions.json") ? ReadJson(f.dir / "prep_submissions.json")
                                                                    : nlohmann::json::array();
  all.push_back({{"time", Now()}, {"elements", sub.element_ids}, {"jobs", sub.job_ids}});
  WriteTextFileAtomic((f.dir / "prep_submissions.json").string(), all.dump(2));
  std::printf("submitted extraction %zu/%zu shard(s), pairs %s, matching %zu/%zu shard(s), plan (jobs %s, afterok "
              "chain)\n",
              extract_missing.size(), s.layout.extract_shards, pairs_done ? "done" : "1", match_missing.size(),
              s.layout.match_shards, Join(sub.job_ids, ", ").c_str());
  std::fflush(stdout);
  return sub;
}

int SubmitPrepOrWait(const SlurmFolder& f, const PrepState& s, const SlurmOptions& o) {
  if (const std::optional<PrepSubmission> last = LastPrepSubmission(f)) {
    const PrepProgress p = LookPrep(f, s.layout, *last);
    if (p.Failed().empty() && !p.plan_done && p.Active() > 0) {
      std::printf("the earlier submission is under way (jobs %s): nothing resubmitted\n", Join(last->job_ids, ",").c_str());
      if (!o.wait) return PrintPrepFollow(f, *last), 0;
      return WaitPrep(f, s.layout, *last, o);
    }
    if (p.Active() > 0) {  // an element still queued or running next to a failed one
      throw InputError("elements of the earlier submission are still in the queue (squeue -j " +
                       Join(last->job_ids, ",") + "); wait until they end (or scancel them), then resume");
    }
    if (!p.blocked.empty()) {
      std::vector<std::string> argv = {"scancel"};
      argv.insert(argv.end(), p.blocked.begin(), p.blocked.end());
      RunCommand(argv);
      std::printf("cancelled %zu earlier step(s) that waited on a failed element\n", p.blocked.size());
    }
  }
  const PrepSubmission sub = SubmitPrep(f, s, o);
  if (!o.wait) return PrintPrepFollow(f, sub), 0;
  return WaitPrep(f, s.layout, sub, o);
}

}  // namespace

SlurmPrepLayout LoadPrepLayout(const std::string& output_dir) {
  const SlurmFolder f(output_dir);
  const nlohmann::json j = ReadJson(f.dir / "prep.json");
  SlurmPrepLayout layout;
  try {
    layout.extract_shards = j.at("extract_shards");
    layout.match_shards = j.at("match_shards");
  } catch (const nlohmann::json::exception& e) {
    throw InputError((f.dir / "prep.json").string() + ": " + e.what());
  }
  std::ifstream in(f.dir / "images.list");
  if (!in) throw InputError((f.dir / "images.list").string() + ": cannot open");
  for (std::string line; std::getline(in, line);)
    if (!line.empty()) layout.image_names.push_back(line);
  return layout;
}

std::vector<StageRecord> LoadStepStages(const std::string& output_dir) {
  const fs::path path = fs::path(output_dir) / "shards" / "stages.json";
  std::vector<StageRecord> stages;
  if (!fs::exists(path)) return stages;
  for (const nlohmann::json& j : ReadJson(path)) {
    StageRecord r;
    r.name = j.value("name", "");
    r.time_s = j.value("time_s", 0.0);
    r.peak_memory_bytes = j.value("peak_memory_bytes", size_t{0});
    r.skipped = j.value("skipped", false);
    r.summary = j.value("summary", "");
    stages.push_back(r);
  }
  return stages;
}

void SaveStepStages(const std::string& output_dir, const std::vector<StageRecord>& stages) {
  nlohmann::json j = nlohmann::json::array();
  for (const StageRecord& s : stages) j.push_back(StageToJson(s));
  fs::create_directories(fs::path(output_dir) / "shards");
  WriteTextFileAtomic((fs::path(output_dir) / "shards" / "stages.json").string(), j.dump(2));
}

int SubmitPreparationToSlurm(const SlurmPrepPlan& plan, const SlurmOptions& o) {
  const SlurmFolder f(plan.output_dir);
  fs::create_directories(f.state);
  fs::create_directories(f.logs);
  if (fs::exists(f.dir / "submissions.json") && fs::exists(f.dir / "plan.json")) {  // planned earlier
    std::printf("the stages before the jobs are done (%s): resuming the jobs\n", (f.dir / "plan.json").string().c_str());
    return ResumeSlurm(plan.output_dir, o);
  }
  PrepState s;
  const size_t n = plan.image_names.size();
  s.layout.image_names = plan.image_names;
  // Shards of about kTargetShardSeconds each (slurm_estimates.h), from the measured time per image
  // and per pair.
  const int shard_cpus = std::max(1, o.shard_cpus);
  s.layout.extract_shards =
      ShardCount(o.extract_shards, n, ExtractSecondsPerImage(plan.sample_pixels), shard_cpus, o.max_running);
  s.layout.match_shards = ShardCount(o.match_shards, plan.expected_pairs, MatchSecondsPerPair(plan.max_features),
                                     shard_cpus, o.max_running);
  if (fs::exists(f.dir / "prep.json")) {  // the shards of an earlier submission stay valid
    const SlurmPrepLayout earlier = LoadPrepLayout(plan.output_dir);
    if (earlier.image_names != plan.image_names)
      throw InputError(plan.output_dir + ": the image folder changed since the earlier submission (" +
                       (f.dir / "images.list").string() + "); use a new --output");
    s.layout = earlier;
  }
  s.extract_cpus = s.match_cpus = std::max(1, o.shard_cpus);
  s.extract_mem = o.shard_mem_mb > 0 ? o.shard_mem_mb : ExtractMemMiB(s.extract_cpus, plan.sample_pixels);
  const int block_images = static_cast<int>(std::min<size_t>(plan.max_images_per_block, n));
  s.match_mem = o.shard_mem_mb > 0 ? o.shard_mem_mb : MatchMemMiB(block_images, plan.max_features, s.match_cpus);
  s.step_cpus = plan.step_threads;
  s.step_mem = o.merge_mem_mb > 0 ? o.merge_mem_mb : PairsMemMiB(n, plan.max_features);
  std::string list;
  for (const std::string& name : plan.image_names) list += name + "\n";
  WriteTextFileAtomic((f.dir / "images.list").string(), list);
  const nlohmann::json j = {{"images", n},
                            {"extract_shards", s.layout.extract_shards},
                            {"match_shards", s.layout.match_shards},
                            {"expected_pairs", plan.expected_pairs},
                            {"target_shard_seconds", kTargetShardSeconds},
                            {"extract_seconds_per_image", ExtractSecondsPerImage(plan.sample_pixels)},
                            {"match_seconds_per_pair", MatchSecondsPerPair(plan.max_features)},
                            {"extract_cpus", s.extract_cpus},
                            {"extract_mem_mib", s.extract_mem},
                            {"match_cpus", s.match_cpus},
                            {"match_mem_mib", s.match_mem},
                            {"step_cpus", s.step_cpus},
                            {"step_mem_mib", s.step_mem},
                            {"step_arguments", plan.step_arguments}};
  WriteTextFileAtomic((f.dir / "prep.json").string(), j.dump(2));
  WritePrepScripts(f, s, plan.step_arguments, plan.step_threads, o);
  std::printf("slurm: %zu images in %zu extraction shard(s), ~%zu pairs in %zu matching shard(s), scripts in %s\n", n,
              s.layout.extract_shards, plan.expected_pairs, s.layout.match_shards, f.dir.string().c_str());
  return SubmitPrepOrWait(f, s, o);
}

// Called by ResumeSlurm when the output folder's preparation is not finished.
int ResumePreparation(const std::string& output_dir, const SlurmOptions& o) {
  const SlurmFolder f(output_dir);
  return SubmitPrepOrWait(f, LoadPrepState(f), o);
}

}  // namespace psfm::cli
