// Wall-clock timer and peak-memory probe used by the stage reports.
#pragma once

#include <chrono>
#include <cstddef>

namespace psfm {

class Timer {
 public:
  Timer() : start_(std::chrono::steady_clock::now()) {}
  void Restart() { start_ = std::chrono::steady_clock::now(); }
  double ElapsedSeconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  std::chrono::steady_clock::time_point start_;
};

// CPU time (user + system) this process has used so far, all threads, in seconds (getrusage).
double ProcessCpuSeconds();

// Peak resident set size of this process so far, in bytes (VmHWM from /proc/self/status).
size_t PeakMemoryBytes();
// Current resident set size, in bytes (VmRSS).
size_t CurrentMemoryBytes();
// Resets the peak counter (writes "5" to /proc/self/clear_refs) so a stage's peak can be
// measured on its own; returns false where the kernel does not allow it.
bool ResetPeakMemory();

}  // namespace psfm
