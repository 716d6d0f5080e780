// OpenBLAS's thread count, which is process-wide (openblas_set_num_threads): set for a scope and
// restored at its end. The dense BAs that factor with LAPACK (ba/bundle_adjustment.h,
// CeresBundleAdjustmentOptions::dense_lapack_min_images) run it with their own num_threads, so
// `--threads 1` stays one thread and a large node does not start a BLAS thread per core. Two
// scopes open at once on different threads (concurrent jobs) each set their count; the last one
// to close restores the count it found, which can be the other scope's (BLAS results do not
// depend on it, only the number of its threads).
#pragma once

namespace psfm {

class ScopedBlasThreads {
 public:
  // num_threads <= 0: leaves the count alone (nothing to restore).
  explicit ScopedBlasThreads(int num_threads);
  ~ScopedBlasThreads();
  ScopedBlasThreads(const ScopedBlasThreads&) = delete;
  ScopedBlasThreads& operator=(const ScopedBlasThreads&) = delete;

 private:
  int previous_ = 0;
};

// OpenBLAS's current thread count (tests).
int BlasThreads();

}  // namespace psfm
