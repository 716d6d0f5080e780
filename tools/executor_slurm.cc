// --executor slurm: the reconstruction jobs as one Slurm job array, the merge as one dependent
// job (see executor.h). psfm writes the sbatch scripts into <output>/slurm/ and calls sbatch,
// squeue (queue state, never accounting) and scancel (the stale merge job on --resume).
//   slurm/plan.json         the jobs (name, spec, images, observations) and the resources asked
//   slurm/jobs.list         element i runs the spec on line i+1
//   slurm/jobs.sbatch       the array script; slurm/merge.sbatch the merge script
//   slurm/submissions.json  every submission: its Slurm job ids and elements
//   slurm/state/            <name>.running / <name>.failed, merge.{running,done,failed}
//   slurm/logs/             one log per element (jobs-<array>_<index>.log) and per merge
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "core/check.h"
#include "features/database.h"
#include "parallel/run_report.h"
#include "tools/command.h"
#include "tools/executor.h"
#include "tools/slurm_internal.h"

namespace psfm::cli {
namespace slurm_internal {

namespace fs = std::filesystem;

// Runs argv[0] (looked up in PATH) with the arguments, no shell; captures its output.
CommandOutput RunCommand(const std::vector<std::string>& argv) {
  CommandOutput result;
  int fds[2];
  if (pipe(fds) != 0) return result;
  const pid_t pid = fork();
  if (pid < 0) {
    close(fds[0]);
    close(fds[1]);
    return result;
  }
  if (pid == 0) {
    dup2(fds[1], STDOUT_FILENO);
    dup2(fds[1], STDERR_FILENO);
    close(fds[0]);
    close(fds[1]);
    std::vector<char*> args;
    for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    execvp(args[0], args.data());
    std::fprintf(stderr, "cannot run %s\n", args[0]);
    _exit(127);
  }
  close(fds[1]);
  char buffer[4096];
  ssize_t n;
  while ((n = read(fds[0], buffer, sizeof(buffer))) > 0) result.output.append(buffer, static_cast<size_t>(n));
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  result.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

std::string Join(const std::vector<std::string>& words, const std::string& sep) {
  std::string s;
  for (size_t i = 0; i < words.size(); ++i) s += (i ? sep : "") + words[i];
  return s;
}

// One shell word: 'text' with each ' written as '\''.
std::string Quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::vector<std::string> SplitWords(const std::string& s) {
  std::istringstream in(s);
  std::vector<std::string> words;
  for (std::string w; in >> w;) words.push_back(w);
  return words;
}

// "0,2-5,9" for {0, 2, 3, 4, 5, 9}.
std::string IndexRanges(const std::vector<size_t>& sorted) {
  std::string s;
  for (size_t i = 0; i < sorted.size();) {
    size_t j = i;
    while (j + 1 < sorted.size() && sorted[j + 1] == sorted[j] + 1) ++j;
    if (!s.empty()) s += ",";
    s += std::to_string(sorted[i]) + (j > i ? "-" + std::to_string(sorted[j]) : "");
    i = j + 1;
  }
  return s;
}

std::string Now() {
  const std::time_t t = std::time(nullptr);
  char buffer[32];
  std::strftime(buffer, sizeof(buffer), "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return buffer;
}

nlohmann::json ReadJson(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path.string() + ": cannot open (not an output of psfm reconstruct --executor slurm?)");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path.string() + ": " + e.what());
  }
}




StoredPlan LoadPlan(const SlurmFolder& f) {
  const nlohmann::json j = ReadJson(f.dir / "plan.json");
  StoredPlan plan;
  try {
    for (const nlohmann::json& job : j.at("jobs"))
      plan.jobs.push_back({job.at("name"), job.at("spec").get<std::string>(), job.at("output_dir").get<std::string>(),
                           job.at("images"), job.at("keypoints"), job.at("threads")});
    plan.wcds_job_first = j.at("wcds_job_first");
    plan.array_cpus = j.at("array_cpus");
    plan.array_mem_mib = j.at("array_mem_mib");
    plan.wcds_cpus = j.at("wcds_cpus");
    plan.wcds_mem_mib = j.at("wcds_mem_mib");
  } catch (const nlohmann::json::exception& e) {
    throw InputError((f.dir / "plan.json").string() + ": " + e.what());
  }
  return plan;
}


nlohmann::json SubmissionToJson(const Submission& s) {
  nlohmann::json elements = nlohmann::json::object();
  for (const auto& [index, id] : s.element_ids) elements[std::to_string(index)] = id;
  return {{"time", Now()}, {"elements", elements}, {"array_jobs", s.array_ids}, {"merge_job", s.merge_id}};
}

std::optional<Submission> LastSubmission(const SlurmFolder& f) {
  if (!fs::exists(f.dir / "submissions.json")) return std::nullopt;
  const nlohmann::json all = ReadJson(f.dir / "submissions.json");
  if (!all.is_array() || all.empty()) return std::nullopt;
  const nlohmann::json& j = all.back();
  Submission s;
  for (const auto& [index, id] : j.at("elements").items()) s.element_ids[std::stoul(index)] = id.get<std::string>();
  s.array_ids = j.at("array_jobs").get<std::vector<std::string>>();
  s.merge_id = j.at("merge_job");
  return s;
}

void AppendSubmission(const SlurmFolder& f, const Submission& s) {
  nlohmann::json all = fs::exists(f.dir / "submissions.json") ? ReadJson(f.dir / "submissions.json")
                                                               : nlohmann::json::array();
  all.push_back(SubmissionToJson(s));
  WriteTextFileAtomic((f.dir / "submissions.json").string(), all.dump(2));
}

// What squeue says about the given jobs (one line per array element): id -> (state, reason).
// Jobs that left the queue are absent. Never uses Slurm's accounting. Throws SqueueError when
// squeue fails for another reason than "none of these jobs is known any more" (e.g. the
// controller does not answer): then nothing can be concluded about the elements.
std::map<std::string, std::pair<std::string, std::string>> QueueState(const std::vector<std::string>& job_ids) {
  std::map<std::string, std::pair<std::string, std::string>> state;
  if (job_ids.empty()) return state;
  const CommandOutput out = RunCommand({"squeue", "-h", "-r", "-j", Join(job_ids, ","), "-o", "%i|%t|%r"});
  if (out.status != 0 && out.output.find("Invalid job id") == std::string::npos)
    throw SqueueError("squeue failed: " + out.output);
  std::istringstream lines(out.output);
  for (std::string line; std::getline(lines, line);) {
    const size_t a = line.find('|'), b = line.rfind('|');
    if (a == std::string::npos || a == b) continue;
    state[line.substr(0, a)] = {line.substr(a + 1, b - a - 1), line.substr(b + 1)};
  }
  return state;
}

std::string SubmitBatch(const std::vector<std::string>& sbatch_args, const fs::path& script) {
  std::vector<std::string> argv = {"sbatch", "--parsable"};
  argv.insert(argv.end(), sbatch_args.begin(), sbatch_args.end());
  argv.push_back(script.string());
  const CommandOutput out = RunCommand(argv);
  std::string id = out.output.substr(0, out.output.find_first_of(";\n"));
  const bool numeric = !id.empty() && std::all_of(id.begin(), id.end(), ::isdigit);
  if (out.status != 0 || !numeric)
    throw InputError("sbatch failed (" + Join(argv, " ") + "): " + out.output);
  return id;
}

// #SBATCH lines common to every job: partition, account, time, the extra options.
std::string CommonDirectives(const SlurmOptions& o) {
  std::string s;
  if (!o.partition.empty()) s += "#SBATCH --partition=" + o.partition + "\n";
  if (!o.account.empty()) s += "#SBATCH --account=" + o.account + "\n";
  if (!o.time_limit.empty()) s += "#SBATCH --time=" + o.time_limit + "\n";
  for (const std::string& w : SplitWords(o.extra)) s += "#SBATCH " + w + "\n";
  return s;
}

// The script body around one psfm call: running marker, then done or failed; a TERM (scancel,
// time limit) marks it failed. `done_test` decides success.
std::string MarkedRun(const std::string& name_expr, const std::string& command, const std::string& done_test,
                      const fs::path& state) {
  std::ostringstream s;
  s << "state=" << Quote(state.string()) << "\n"
    << "name=" << name_expr << "\n"
    << "rm -f \"$state/$name.failed\" \"$state/$name.done\"\n"
    << "echo \"$SLURM_JOB_ID $(hostname)\" >\"$state/$name.running\"\n"
    << "trap 'mv -f \"$state/$name.running\" \"$state/$name.failed\"; exit 143' TERM\n"
    << command << " &\n"
    << "wait $!\n"
    << "rc=$?\n"
    << "if " << done_test << "; then\n"
    << "  mv -f \"$state/$name.running\" \"$state/$name.done\"\n"
    << "  exit 0\n"
    << "fi\n"
    << "mv -f \"$state/$name.running\" \"$state/$name.failed\"\n"
    << "exit $((rc == 0 ? 1 : rc))\n";
  return s.str();
}

void WriteScripts(const SlurmPlan& plan, const StoredPlan& stored, const SlurmOptions& o, const SlurmFolder& f,
                  int merge_mem_mib) {
  const std::string psfm = fs::canonical("/proc/self/exe").string();
  const std::string cwd = fs::current_path().string();
  std::string list;
  for (const PlannedJob& job : stored.jobs) list += job.spec.string() + "\n";
  WriteTextFileAtomic((f.dir / "jobs.list").string(), list);
  std::ostringstream jobs;
  jobs << "#!/bin/bash\n"
       << "# The reconstruction jobs of " << f.out.string() << " as one Slurm job array, written by\n"
       << "# `psfm reconstruct --executor slurm`: element i runs the job spec on line i+1 of jobs.list\n"
       << "# (0 = the WCDS model, then one per cluster). A job only reads the database and writes its\n"
       << "# folder under a temporary name, renamed when complete (jobs/<name>/job.json); a finished\n"
       << "# job is not redone. Resubmit what is missing: psfm reconstruct --executor slurm --resume "
       << f.out.string() << "\n"
       << (stored.wcds_job_first ? "# Self-calibration: element 0 is submitted alone (--cpus-per-task=" +
                                       std::to_string(stored.wcds_cpus) + " --mem=" +
                                       std::to_string(stored.wcds_mem_mib) +
                                       "M on the sbatch line) and the others depend on it.\n"
                                 : "")
       << "#SBATCH --job-name=psfm-jobs\n"
       << "#SBATCH --output=" << (f.logs / "jobs-%A_%a.log").string() << "\n"
       << "#SBATCH --chdir=" << cwd << "\n"
       << "#SBATCH --ntasks=1\n"
       << "#SBATCH --cpus-per-task=" << stored.array_cpus << "\n"
       << "#SBATCH --mem=" << stored.array_mem_mib << "M\n"
       << CommonDirectives(o) << "set -u\n"
       << "spec=$(sed -n \"$((SLURM_ARRAY_TASK_ID + 1))p\" " << Quote((f.dir / "jobs.list").string()) << ")\n"
       << MarkedRun("$(basename \"$spec\" .spec.json)", Quote(psfm) + " reconstruct --job \"$spec\"",
                    "[ -f \"${spec%.spec.json}/job.json\" ]", f.state);
  WriteTextFileAtomic((f.dir / "jobs.sbatch").string(), jobs.str());
  std::string merge_command = Quote(psfm) + " reconstruct";
  for (const std::string& a : plan.merge_arguments) merge_command += " " + Quote(a);
  std::ostringstream merge;
  merge << "#!/bin/bash\n"
        << "# Merging, final BA, GPS alignment, geo-referencing and the report of " << f.out.string() << ",\n"
        << "# submitted with an afterok dependency on the job array; it refuses to merge unless every job\n"
        << "# has its finished folder (--merge-only).\n"
        << "#SBATCH --job-name=psfm-merge\n"
        << "#SBATCH --output=" << (f.logs / "merge-%j.log").string() << "\n"
        << "#SBATCH --chdir=" << cwd << "\n"
        << "#SBATCH --ntasks=1\n"
        << "#SBATCH --cpus-per-task=" << plan.merge_threads << "\n"
        << "#SBATCH --mem=" << merge_mem_mib << "M\n"
        << CommonDirectives(o) << "set -u\n"
        << MarkedRun("merge", merge_command, "[ $rc -eq 0 ]", f.state);
  WriteTextFileAtomic((f.dir / "merge.sbatch").string(), merge.str());
  fs::permissions(f.dir / "jobs.sbatch", fs::perms::owner_exec, fs::perm_options::add);
  fs::permissions(f.dir / "merge.sbatch", fs::perms::owner_exec, fs::perm_options::add);
}

// Counts of the elements of one submission, from the markers and the queue.
struct Progress {
  size_t done = 0, running = 0, queued = 0;
  std::vector<std::string> failed;  // failed marker, left the queue without a result, or blocked
  std::vector<std::string> blocked; // Slurm ids of elements waiting on a failed one (never run)
  std::string merge;                // queued, running, done, failed, never (dependency), gone
  std::string Line(size_t num_jobs) const {
    std::ostringstream s;
    s << "slurm: jobs " << done << "/" << num_jobs << " done, " << running << " running, " << queued
      << " queued, " << failed.size() << " failed | merge " << merge;
    return s.str();
  }
};

Progress Look(const SlurmFolder& f, const StoredPlan& plan, const Submission& sub) {
  std::vector<std::string> ids = sub.array_ids;
  ids.push_back(sub.merge_id);
  const auto queue = QueueState(ids);
  Progress p;
  for (size_t i = 0; i < plan.jobs.size(); ++i) {
    const PlannedJob& job = plan.jobs[i];
    if (job.Done()) {
      ++p.done;
      continue;
    }
    auto e = sub.element_ids.find(i);
    auto q = e == sub.element_ids.end() ? queue.end() : queue.find(e->second);
    if (fs::exists(f.state / (job.name + ".failed")) || q == queue.end()) p.failed.push_back(job.name);
    else if (q->second.second == "DependencyNeverSatisfied") p.failed.push_back(job.name), p.blocked.push_back(q->first);
    else if (q->second.first == "PD") ++p.queued;
    else ++p.running;
  }
  const auto m = queue.find(sub.merge_id);
  if (fs::exists(f.state / "merge.done")) p.merge = "done";
  else if (fs::exists(f.state / "merge.failed")) p.merge = "failed";
  else if (m == queue.end()) p.merge = "gone";
  else if (m->second.second == "DependencyNeverSatisfied") p.merge = "never (an element failed)";
  else p.merge = m->second.first == "PD" ? "queued" : "running";
  return p;
}

void PrintFollow(const SlurmFolder& f, const Submission& sub) {
  std::vector<std::string> ids = sub.array_ids;
  ids.push_back(sub.merge_id);
  std::printf("follow: squeue -j %s   (logs: %s)\n", Join(ids, ",").c_str(), f.logs.string().c_str());
  std::printf("wait:   psfm reconstruct --executor slurm --resume %s --wait   (also resubmits failed elements)\n",
              f.out.string().c_str());
}

// --wait: polls until the merge job ends, or until it can no longer run (an element failed).
int Wait(const SlurmFolder& f, const StoredPlan& plan, const Submission& sub, const SlurmOptions& o) {
  std::string last;
  for (;;) {
    Progress p;
    try {
      p = Look(f, plan, sub);
    } catch (const SqueueError& e) {  // the controller is busy or restarting: look again later
      Warn(e.what());
      std::this_thread::sleep_for(std::chrono::duration<double>(o.poll_s));
      continue;
    }
    const std::string line = p.Line(plan.jobs.size());
    if (line != last) std::printf("%s\n", line.c_str()), std::fflush(stdout), last = line;
    if (p.merge == "done") {
      const fs::path log = f.logs / ("merge-" + sub.merge_id + ".log");
      std::ifstream in(log);
      for (std::string l; std::getline(in, l);)
        if (l.rfind("time ", 0) == 0 || l.rfind("geo-referenced", 0) == 0) std::printf("merge: %s\n", l.c_str());
      std::printf("model in %s (merge log %s)\n", (f.out / "sparse").string().c_str(), log.string().c_str());
      return 0;
    }
    const bool elements_over = p.running == 0 && p.queued == 0;
    if (p.merge == "failed" || p.merge == "gone" || (!p.failed.empty() && (elements_over || p.merge[0] == 'n'))) {
      if (!p.failed.empty())
        std::fprintf(stderr, "psfm reconstruct: element(s) failed: %s; the merge does not run on partial results\n",
                     Join(p.failed, ", ").c_str());
      else
        std::fprintf(stderr, "psfm reconstruct: the merge job %s %s (log %s)\n", sub.merge_id.c_str(),
                     p.merge == "failed" ? "failed" : "left the queue without a result",
                     (f.logs / ("merge-" + sub.merge_id + ".log")).string().c_str());
      std::fprintf(stderr, "resume: psfm reconstruct --executor slurm --resume %s [--wait]\n", f.out.string().c_str());
      return 1;
    }
    std::this_thread::sleep_for(std::chrono::duration<double>(o.poll_s));
  }
}

// Submits the unfinished elements (the WCDS element first and alone when the others depend on
// it) and the merge; records the submission.
Submission Submit(const SlurmFolder& f, const StoredPlan& plan, const SlurmOptions& o) {
  std::vector<size_t> missing;
  for (size_t i = 0; i < plan.jobs.size(); ++i)
    if (!plan.jobs[i].Done()) missing.push_back(i);
  fs::create_directories(f.state);
  fs::create_directories(f.logs);
  for (size_t i : missing)
    for (const char* ext : {".failed", ".running", ".done"}) fs::remove(f.state / (plan.jobs[i].name + ext));
  for (const char* m : {"merge.failed", "merge.running", "merge.done"}) fs::remove(f.state / m);
  Submission s;
  std::vector<std::string> after;
  const std::string throttle = o.max_running > 0 ? "%" + std::to_string(o.max_running) : "";
  if (plan.wcds_job_first && !missing.empty() && missing[0] == 0) {
    const std::string id =
        SubmitBatch({"--array=0", "--cpus-per-task=" + std::to_string(plan.wcds_cpus),
                     "--mem=" + std::to_string(plan.wcds_mem_mib) + "M"},
                    f.dir / "jobs.sbatch");
    s.array_ids.push_back(id);
    s.element_ids[0] = id + "_0";
    after.push_back(id);
    missing.erase(missing.begin());
  }
  if (!missing.empty()) {
    std::vector<std::string> args = {"--array=" + IndexRanges(missing) + throttle};
    if (!after.empty()) args.push_back("--dependency=afterok:" + after[0]);
    const std::string id = SubmitBatch(args, f.dir / "jobs.sbatch");
    s.array_ids.push_back(id);
    for (size_t i : missing) s.element_ids[i] = id + "_" + std::to_string(i);
    after.push_back(id);
  }
  std::vector<std::string> merge_args;
  if (!after.empty()) merge_args.push_back("--dependency=afterok:" + Join(after, ":"));
  s.merge_id = SubmitBatch(merge_args, f.dir / "merge.sbatch");
  AppendSubmission(f, s);
  std::printf("submitted %zu array element(s) of %zu (job%s %s) and the merge (job %s, afterok)\n",
              s.element_ids.size(), plan.jobs.size(), s.array_ids.size() > 1 ? "s" : "",
              s.array_ids.empty() ? "none" : Join(s.array_ids, ", ").c_str(), s.merge_id.c_str());
  std::fflush(stdout);
  return s;
}

// An earlier submission still in the queue: nothing new may be submitted while elements run
// (they would run twice); its merge job is cancelled if it can never run.
enum class Earlier { kNone, kUnderWay, kCancelled };
Earlier CheckEarlier(const SlurmFolder& f, const StoredPlan& plan) {
  const std::optional<Submission> last = LastSubmission(f);
  if (!last) return Earlier::kNone;
  const Progress p = Look(f, plan, *last);
  if (p.merge == "queued" && p.failed.empty()) return Earlier::kUnderWay;
  if (p.merge == "running") return Earlier::kUnderWay;
  if (p.running + p.queued > 0)
    throw InputError("elements of the earlier submission are still in the queue (squeue -j " +
                     Join(last->array_ids, ",") + "); wait until they end (or scancel them), then resume");
  if (!p.blocked.empty()) {  // e.g. the cluster elements behind a failed WCDS element
    std::vector<std::string> argv = {"scancel"};
    argv.insert(argv.end(), p.blocked.begin(), p.blocked.end());
    RunCommand(argv);
    std::printf("cancelled %zu earlier element(s) that waited on a failed one\n", p.blocked.size());
  }
  if (p.merge == "queued" || p.merge[0] == 'n') {
    RunCommand({"scancel", last->merge_id});
    std::printf("cancelled the earlier merge job %s (it waited on a failed element)\n", last->merge_id.c_str());
    return Earlier::kCancelled;
  }
  return Earlier::kNone;
}

int SubmitOrWait(const SlurmFolder& f, const StoredPlan& plan, const SlurmOptions& o) {
  if (CheckEarlier(f, plan) == Earlier::kUnderWay) {
    const Submission last = *LastSubmission(f);
    std::printf("the earlier submission is under way (merge job %s): nothing resubmitted\n", last.merge_id.c_str());
    if (!o.wait) return PrintFollow(f, last), 0;
    return Wait(f, plan, last, o);
  }
  const Submission s = Submit(f, plan, o);
  if (!o.wait) return PrintFollow(f, s), 0;
  return Wait(f, plan, s, o);
}

}  // namespace slurm_internal

using namespace slurm_internal;

void RequireSlurmCommands() {
  const char* path = std::getenv("PATH");
  for (const char* tool : {"sbatch", "squeue", "scancel"}) {
    bool found = false;
    std::istringstream dirs(path != nullptr ? path : "");
    for (std::string d; !found && std::getline(dirs, d, ':');) found = !d.empty() && access((d + "/" + tool).c_str(), X_OK) == 0;
    if (!found) throw InputError(std::string("--executor slurm: no ") + tool + " on the PATH (Slurm's client commands)");
  }
}

int SubmitToSlurm(const SlurmPlan& plan, const SlurmOptions& o) {
  const SlurmFolder f(plan.output_dir);
  fs::create_directories(f.state);
  fs::create_directories(f.logs);
  StoredPlan stored;
  stored.wcds_job_first = plan.wcds_job_first;
  size_t total_keypoints = 0, largest = 0, wcds_keypoints = 0;
  {
    const Database db(plan.database_path, DatabaseModeForJobs(plan.database_path));
    for (size_t i = 0; i < plan.jobs.size(); ++i) {
      const ReconstructionJob& job = plan.jobs[i];
      PlannedJob p{job.name, fs::absolute(job.output_dir + ".spec.json"), fs::absolute(job.output_dir),
                   job.image_ids.size(), 0, std::max(1, job.mapper.num_threads)};
      for (image_t id : job.image_ids) p.keypoints += db.NumKeypoints(id);
      total_keypoints += p.keypoints;
      if (i == 0 && plan.wcds_job_first) {
        wcds_keypoints = p.keypoints;
        stored.wcds_cpus = p.threads;
      } else {
        largest = std::max(largest, p.keypoints);
        stored.array_cpus = std::max(stored.array_cpus, p.threads);
      }
      stored.jobs.push_back(std::move(p));
    }
  }
  stored.array_mem_mib = o.mem_per_job_mb > 0 ? o.mem_per_job_mb : JobMemMiB(largest);
  stored.wcds_mem_mib = o.mem_per_job_mb > 0 ? o.mem_per_job_mb : JobMemMiB(wcds_keypoints);
  const int merge_mem = o.merge_mem_mb > 0 ? o.merge_mem_mb : JobMemMiB(total_keypoints);
  nlohmann::json j;
  j["jobs"] = nlohmann::json::array();
  for (const PlannedJob& p : stored.jobs)
    j["jobs"].push_back({{"name", p.name}, {"spec", p.spec.string()}, {"output_dir", p.output_dir.string()},
                         {"images", p.images}, {"keypoints", p.keypoints}, {"threads", p.threads}});
  j["wcds_job_first"] = stored.wcds_job_first;
  j["array_cpus"] = stored.array_cpus;
  j["array_mem_mib"] = stored.array_mem_mib;
  j["wcds_cpus"] = stored.wcds_cpus;
  j["wcds_mem_mib"] = stored.wcds_mem_mib;
  j["merge_cpus"] = plan.merge_threads;
  j["merge_mem_mib"] = merge_mem;
  j["merge_arguments"] = plan.merge_arguments;
  WriteScripts(plan, stored, o, f, merge_mem);
  WriteTextFileAtomic((f.dir / "plan.json").string(), j.dump(2));
  nlohmann::json stages = nlohmann::json::array();
  for (const StageRecord& stage : plan.planning_stages) stages.push_back(StageToJson(stage));
  WriteTextFileAtomic((f.dir / "planning_stages.json").string(), stages.dump(2));
  std::printf("slurm: %zu jobs (%s), scripts in %s\n", stored.jobs.size(),
              stored.wcds_job_first ? "the WCDS job first: self-calibration" : "one array", f.dir.string().c_str());
  return SubmitOrWait(f, stored, o);
}

int ResumeSlurm(const std::string& output_dir, const SlurmOptions& o) {
  const SlurmFolder f(output_dir);
  if (fs::exists(f.dir / "prep.json") && !(fs::exists(f.dir / "plan.json") && fs::exists(f.dir / "submissions.json")))
    return ResumePreparation(output_dir, o);
  const StoredPlan plan = LoadPlan(f);
  size_t done = 0;
  for (const PlannedJob& job : plan.jobs) done += job.Done();
  if (done == plan.jobs.size() && fs::exists(f.state / "merge.done")) {
    std::printf("nothing to resume: all %zu jobs and the merge are finished (%s)\n", plan.jobs.size(),
                (f.out / "sparse").string().c_str());
    return 0;
  }
  return SubmitOrWait(f, plan, o);
}

void AddPlanningStages(const std::string& output_dir, nlohmann::json* report_json) {
  const fs::path path = SlurmFolder(output_dir).dir / "planning_stages.json";
  if (!fs::exists(path) || !report_json->contains("stages")) return;
  const nlohmann::json planned = ReadJson(path);
  for (nlohmann::json& stage : (*report_json)["stages"]) {
    if (!stage.value("skipped", false)) continue;
    for (const nlohmann::json& p : planned)
      if (p.value("name", "") == stage.value("name", "-")) stage = p;
  }
  (*report_json)["executor"] = "slurm";
}

JobExecutor::RunJobs FinishedJobsOnly() {
  return [](const std::vector<ReconstructionJob>& jobs, const ProgressCallback&) {
    std::vector<JobResult> results;
    std::vector<std::string> missing;
    for (const ReconstructionJob& job : jobs) {
      std::optional<JobResult> r = LoadJobResult(job);
      if (!r) {
        missing.push_back(job.name);
        continue;
      }
      // Finished by an array element, not by an earlier run of this command.
      const std::string prefix = "reused finished job (";
      if (r->message.rfind(prefix, 0) == 0) r->message = r->message.substr(prefix.size(), r->message.size() - prefix.size() - 1);
      r->reused = false;
      results.push_back(std::move(*r));
    }
    if (!missing.empty())
      throw InputError("--merge-only: job(s) " + Join(missing, ", ") +
                       " have no finished folder (jobs/<name>/job.json for this spec); nothing is merged from "
                       "partial results (resubmit them: psfm reconstruct --executor slurm --resume OUTPUT)");
    return results;
  };
}

std::vector<std::string> ParsedArguments(const CLI::App& app, const std::vector<std::string>& skip) {
  std::vector<std::string> args;
  for (const CLI::Option* opt : app.get_options()) {
    if (opt->count() == 0 || opt->get_lnames().empty()) continue;
    const std::string name = "--" + opt->get_lnames()[0];
    if (std::find(skip.begin(), skip.end(), name) != skip.end()) continue;
    if (opt->get_expected_max() == 0) {  // a flag
      args.push_back(name);
      continue;
    }
    for (const std::string& value : opt->results()) {
      args.push_back(name);
      args.push_back(value);
    }
  }
  return args;
}

}  // namespace psfm::cli
