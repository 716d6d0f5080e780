// Progress reporting from library stages. Stages never print; they call a callback that the
// CLI turns into a progress bar (terminal) or periodic lines (logs). An empty callback is fine.
#pragma once

#include <cstddef>
#include <functional>
#include <string>

namespace psfm {

// (stage name, items done, items total). Called from any thread; implementations must be
// thread-safe. total == 0 means "unknown".
using ProgressCallback = std::function<void(const std::string& stage, size_t done, size_t total)>;

inline void ReportProgress(const ProgressCallback& cb, const std::string& stage, size_t done, size_t total) {
  if (cb) cb(stage, done, total);
}

}  // namespace psfm
