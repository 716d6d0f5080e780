#include "tools/command.h"

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <map>
#include <mutex>

#include "core/timer.h"

namespace psfm::cli {
namespace {
std::atomic<int> g_verbosity{static_cast<int>(Verbosity::kNormal)};
}

std::vector<CommandSpec>& CommandTable() {
  static std::vector<CommandSpec> table;
  return table;
}

std::string VersionString() {
#ifdef PSFM_VERSION
  return std::string("psfm ") + PSFM_VERSION;
#else
  return "psfm (unknown version)";
#endif
}

CLI::Option* AddThreadsOption(CLI::App& app, int* value, const std::string& what) {
  *value = 0;
  return app.add_option("--threads", *value, std::string(kThreadsHelp) + (what.empty() ? "" : " (" + what + ")"))
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
}

Verbosity GetVerbosity() { return static_cast<Verbosity>(g_verbosity.load()); }
void SetVerbosity(Verbosity v) { g_verbosity.store(static_cast<int>(v)); }

void Info(const std::string& msg) {
  if (GetVerbosity() >= Verbosity::kNormal) std::cerr << msg << "\n";
}
void Verbose(const std::string& msg) {
  if (GetVerbosity() >= Verbosity::kVerbose) std::cerr << msg << "\n";
}
void Warn(const std::string& msg) { std::cerr << "warning: " << msg << "\n"; }

ProgressCallback MakeProgress() {
  struct State {
    std::mutex mutex;
    std::map<std::string, psfm::Timer> started;
    double last_print = -1e9;
    psfm::Timer clock;
    bool tty = isatty(fileno(stderr)) != 0;
  };
  auto state = std::make_shared<State>();
  return [state](const std::string& stage, size_t done, size_t total) {
    if (GetVerbosity() == Verbosity::kQuiet) return;
    std::lock_guard<std::mutex> lock(state->mutex);
    auto it = state->started.find(stage);
    if (it == state->started.end()) it = state->started.emplace(stage, psfm::Timer()).first;
    const double elapsed = it->second.ElapsedSeconds();
    const double now = state->clock.ElapsedSeconds();
    const bool finished = total > 0 && done >= total;
    const double min_interval = state->tty ? 0.1 : 5.0;
    if (!finished && now - state->last_print < min_interval) return;
    state->last_print = now;
    const double rate = elapsed > 0 ? done / elapsed : 0.0;
    char line[256];
    if (total > 0) {
      const double frac = std::min(1.0, static_cast<double>(done) / total);
      const double eta = rate > 0 ? (total - std::min(done, total)) / rate : 0.0;
      if (state->tty) {
        const int width = 30, filled = static_cast<int>(frac * width);
        std::string bar(filled, '#');
        bar.resize(width, '.');
        std::snprintf(line, sizeof(line), "\r%-22s [%s] %zu/%zu %5.1f%% %.1f/s ETA %.0fs   ", stage.c_str(),
                      bar.c_str(), done, total, 100 * frac, rate, eta);
      } else {
        std::snprintf(line, sizeof(line), "%s: %zu/%zu (%.1f%%, %.1f/s, ETA %.0fs)\n", stage.c_str(), done, total,
                      100 * frac, rate, eta);
      }
    } else {
      std::snprintf(line, sizeof(line), state->tty ? "\r%-22s %zu (%.1f/s)   " : "%s: %zu (%.1f/s)\n",
                    stage.c_str(), done, rate);
    }
    std::cerr << line;
    if (state->tty && finished) std::cerr << "\n";
    std::cerr.flush();
    if (finished) state->started.erase(stage);
  };
}

}  // namespace psfm::cli
