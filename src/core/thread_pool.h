// Parallel-for over an index range with a fixed number of threads (std::thread workers pulling from an atomic counter).
// Work items must write to disjoint outputs; results must not depend on the thread count.
#pragma once

#include <cstddef>
#include <functional>

namespace psfm {

// Number of hardware threads (>= 1).
int HardwareThreads();
// Resolves a user thread count: <= 0 means all hardware threads.
int ResolveThreads(int num_threads);

// Calls fn(i) for i in [begin, end) on up to num_threads threads (<= 0: all cores).
// Exceptions thrown by fn are rethrown on the calling thread (the first one wins).
void ParallelFor(size_t begin, size_t end, int num_threads, const std::function<void(size_t)>& fn);

}  // namespace psfm
