#include "core/blas_threads.h"

#include <cblas.h>

#include "core/thread_pool.h"

namespace psfm {

ScopedBlasThreads::ScopedBlasThreads(int num_threads) {
  if (num_threads <= 0) return;
  previous_ = openblas_get_num_threads();
  openblas_set_num_threads(ResolveThreads(num_threads));
}

ScopedBlasThreads::~ScopedBlasThreads() {
  if (previous_ > 0) openblas_set_num_threads(previous_);
}

int BlasThreads() { return openblas_get_num_threads(); }

}  // namespace psfm
