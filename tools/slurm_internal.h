// Internals of the Slurm executor shared by executor_slurm.cc (the reconstruction jobs and the
// merge) and executor_slurm_prepare.cc (the stages before the jobs as Slurm jobs).
#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/check.h"
#include "tools/executor.h"
#include "tools/slurm_estimates.h"

namespace psfm::cli::slurm_internal {

namespace fs = std::filesystem;


struct CommandOutput {
  int status = -1;     // exit status; -1: could not start or killed
  std::string output;  // stdout and stderr
};

// Runs argv[0] (looked up in PATH) with the arguments, no shell; captures its output.
CommandOutput RunCommand(const std::vector<std::string>& argv);
std::string Join(const std::vector<std::string>& words, const std::string& sep);
std::string Quote(const std::string& s);  // one shell word
std::string IndexRanges(const std::vector<size_t>& sorted);  // "0,2-5,9"
std::string Now();
nlohmann::json ReadJson(const fs::path& path);

// Paths of one output folder's Slurm files.
struct SlurmFolder {
  fs::path out, dir, state, logs;
  explicit SlurmFolder(const std::string& output_dir)
      : out(fs::absolute(output_dir)), dir(out / "slurm"), state(dir / "state"), logs(dir / "logs") {}
};

// One job of the plan, as plan.json stores it.
struct PlannedJob {
  std::string name;
  fs::path spec;        // absolute
  fs::path output_dir;  // absolute; done when it holds job.json
  size_t images = 0, keypoints = 0;
  int threads = 1;
  bool Done() const { return fs::exists(output_dir / "job.json"); }
};

struct StoredPlan {
  std::vector<PlannedJob> jobs;
  bool wcds_job_first = false;
  int array_cpus = 1, array_mem_mib = kMinMemMiB;  // what jobs.sbatch asks
  int wcds_cpus = 1, wcds_mem_mib = kMinMemMiB;     // the WCDS element, when submitted first
};

StoredPlan LoadPlan(const SlurmFolder& f);

// One submission: which Slurm job runs which element, and the merge job.
struct Submission {
  std::map<size_t, std::string> element_ids;  // job index -> "<array id>_<index>"
  std::vector<std::string> array_ids;
  std::string merge_id;
};

std::optional<Submission> LastSubmission(const SlurmFolder& f);

// What squeue says about the given jobs: id -> (state, reason); jobs that left the queue are
// absent. Throws SqueueError when squeue fails (nothing can be concluded then).
struct SqueueError : InputError {
  using InputError::InputError;
};
std::map<std::string, std::pair<std::string, std::string>> QueueState(const std::vector<std::string>& job_ids);

// sbatch --parsable ARGS SCRIPT; the job id. Throws InputError when sbatch fails.
std::string SubmitBatch(const std::vector<std::string>& sbatch_args, const fs::path& script);
// #SBATCH lines common to every job: partition, account, time, the extra options.
std::string CommonDirectives(const SlurmOptions& o);
// The script body around one psfm call: running marker, then done or failed (state/<name>.*).
std::string MarkedRun(const std::string& name_expr, const std::string& command, const std::string& done_test,
                      const fs::path& state);
// --wait on the jobs array and the merge of a submission.
int Wait(const SlurmFolder& f, const StoredPlan& plan, const Submission& sub, const SlurmOptions& o);

}  // namespace psfm::cli::slurm_internal
