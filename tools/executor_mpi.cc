// --executor mpi: `mpirun -np N psfm reconstruct ... --executor mpi`. Rank 0 runs the pipeline
// (extraction .. job plan, then merging and the outputs); the jobs go to ranks 1..N-1, largest
// first, one at a time per rank, as job-spec JSON; a rank runs RunReconstructionJob (the same
// call as `psfm reconstruct --job`) and answers with the result summary; rank 0 then loads the
// finished folder. Ranks share the output folder (one machine or a shared file system).
// Idle ranks poll with MPI_Iprobe and sleep, so waiting ranks do not spin a core.
#include <mpi.h>

#include <algorithm>
#include <chrono>
#include <deque>
#include <thread>

#include <nlohmann/json.hpp>

#include "core/check.h"
#include "core/progress.h"
#include "tools/executor.h"

namespace psfm::cli {
namespace {

constexpr int kTagJob = 1;     // rank 0 -> worker: a job spec (JSON text)
constexpr int kTagStop = 2;    // rank 0 -> worker: no more jobs
constexpr int kTagResult = 3;  // worker -> rank 0: {"result": ...} or {"error": ...}
constexpr auto kPollInterval = std::chrono::milliseconds(5);

void SendText(const std::string& text, int rank, int tag) {
  MPI_Send(text.data(), static_cast<int>(text.size()), MPI_CHAR, rank, tag, MPI_COMM_WORLD);
}

// Waits (polling) for a message from `source` (or any) and receives it as text.
std::string ReceiveText(int source, MPI_Status* status) {
  for (int flag = 0;;) {
    MPI_Iprobe(source, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, status);
    if (flag) break;
    std::this_thread::sleep_for(kPollInterval);
  }
  int size = 0;
  MPI_Get_count(status, MPI_CHAR, &size);
  std::string text(static_cast<size_t>(size), '\0');
  MPI_Recv(text.data(), size, MPI_CHAR, status->MPI_SOURCE, status->MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  return text;
}

void WorkerLoop() {
  for (;;) {
    MPI_Status status;
    const std::string text = ReceiveText(0, &status);
    if (status.MPI_TAG == kTagStop) return;
    nlohmann::json reply;
    try {
      const JobResult r = RunReconstructionJob(JobFromJson(nlohmann::json::parse(text)));
      reply["result"] = JobResultToJson(r);
    } catch (const std::exception& e) {
      reply["error"] = e.what();
    }
    SendText(reply.dump(), 0, kTagResult);
  }
}

// The finished job as the pipeline needs it: the worker's summary with the models from the folder.
JobResult Collect(const ReconstructionJob& job, const nlohmann::json& reply) {
  JobResult r;
  if (reply.contains("result")) {
    r = JobResultFromJson(reply.at("result"));
    std::optional<JobResult> stored = LoadJobResult(job);
    if (stored) {
      r.models = std::move(stored->models);
      r.model_dir = stored->model_dir;
      return r;
    }
    r.message = "job folder not found after the run on another rank";
  } else {
    r.message = "job failed: " + reply.value("error", std::string("unknown error"));
  }
  r.name = job.name;
  r.success = false;
  r.num_images = job.image_ids.size();
  r.models.clear();
  return r;
}

std::vector<JobResult> RunOnRanks(const std::vector<ReconstructionJob>& jobs, int num_ranks,
                                  const ProgressCallback& progress) {
  std::vector<size_t> order(jobs.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return jobs[a].image_ids.size() > jobs[b].image_ids.size(); });
  std::deque<size_t> queue(order.begin(), order.end());
  std::vector<JobResult> results(jobs.size());
  std::vector<long> running(num_ranks, -1);  // job index per rank
  size_t done = 0, busy = 0;
  ReportProgress(progress, "jobs", 0, jobs.size());
  for (;;) {
    for (int rank = 1; rank < num_ranks && !queue.empty(); ++rank) {
      if (running[rank] >= 0) continue;
      running[rank] = static_cast<long>(queue.front());
      queue.pop_front();
      SendText(JobToJson(jobs[running[rank]]).dump(), rank, kTagJob);
      ++busy;
    }
    if (busy == 0) break;
    MPI_Status status;
    const std::string text = ReceiveText(MPI_ANY_SOURCE, &status);
    PSFM_CHECK(status.MPI_TAG == kTagResult);
    const size_t i = static_cast<size_t>(running[status.MPI_SOURCE]);
    running[status.MPI_SOURCE] = -1;
    --busy;
    results[i] = Collect(jobs[i], nlohmann::json::parse(text));
    ReportProgress(progress, "jobs", ++done, jobs.size());
  }
  return results;
}

}  // namespace

bool MpiAvailable() { return true; }

int RunWithMpi(int num_threads, const std::function<int(const JobExecutor::RunJobs&)>& rank0) {
  int provided = 0;
  MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  if (rank != 0) {
    WorkerLoop();
    MPI_Finalize();
    return 0;
  }
  const JobExecutor::RunJobs run = [size, num_threads](const std::vector<ReconstructionJob>& jobs,
                                                       const ProgressCallback& progress) {
    if (size == 1) return RunReconstructionJobs(jobs, num_threads, progress);
    return RunOnRanks(jobs, size, progress);
  };
  int rc = 3;
  try {
    rc = rank0(run);
  } catch (...) {
    for (int r = 1; r < size; ++r) SendText("", r, kTagStop);
    MPI_Finalize();
    throw;
  }
  for (int r = 1; r < size; ++r) SendText("", r, kTagStop);
  MPI_Finalize();
  return rc;
}

}  // namespace psfm::cli
