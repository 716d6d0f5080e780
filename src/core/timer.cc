#include "core/timer.h"

#include <sys/resource.h>

#include <fstream>
#include <sstream>
#include <string>

namespace psfm {
namespace {

size_t ReadStatusKb(const std::string& key) {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.compare(0, key.size(), key) == 0) {
      std::istringstream s(line.substr(key.size() + 1));
      size_t kb = 0;
      s >> kb;
      return kb;
    }
  }
  return 0;
}

}  // namespace

double ProcessCpuSeconds() {
  rusage usage{};
  if (getrusage(RUSAGE_SELF, &usage) != 0) return 0;
  const auto seconds = [](const timeval& t) { return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec); };
  return seconds(usage.ru_utime) + seconds(usage.ru_stime);
}

size_t PeakMemoryBytes() { return ReadStatusKb("VmHWM") * 1024; }
size_t CurrentMemoryBytes() { return ReadStatusKb("VmRSS") * 1024; }

bool ResetPeakMemory() {
  std::ofstream out("/proc/self/clear_refs");
  if (!out) return false;
  out << "5";
  return static_cast<bool>(out);
}

}  // namespace psfm
