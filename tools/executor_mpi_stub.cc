// --executor mpi in a build without MPI (CMake option PSFM_WITH_MPI off or MPI not found).
#include "core/check.h"
#include "tools/executor.h"

namespace psfm::cli {

bool MpiAvailable() { return false; }

int RunWithMpi(int, const std::function<int(const JobExecutor::RunJobs&)>&) {
  throw InputError("--executor mpi: this psfm was built without MPI (install libopenmpi-dev and rebuild)");
}

}  // namespace psfm::cli
