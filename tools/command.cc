#include "tools/command.h"

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <map>
#include <mutex>
#include <optional>
#include <string>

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

std::optional<std::string> ProgressLines::Next(const std::string& stage, size_t done, size_t total, double now) {
  const bool finished = total > 0 && done >= total;
  auto it = started_.find(stage);
  if (it != started_.end() && it->second.finished) {
    if (finished) return std::nullopt;  // the finished line of this run was printed
    started_.erase(it);                 // the stage runs again
    it = started_.end();
  }
  if (it == started_.end()) it = started_.emplace(stage, Run{now, false}).first;
  const double elapsed = now - it->second.start;
  const double min_interval = tty_ ? 0.1 : 5.0;
  if (!finished && now - last_print_ < min_interval) return std::nullopt;
  last_print_ = now;
  it->second.finished = finished;
  // A rate needs a measured interval: a stage whose first report is already its last has none.
  const bool timed = elapsed >= 1e-3;
  const double rate = timed ? done / elapsed : 0.0;
  // Slow stages (a mapper job registers an image every few seconds) read per minute or hour.
  char rate_text[32];
  if (rate >= 0.1 || rate == 0.0)
    std::snprintf(rate_text, sizeof(rate_text), "%.1f/s", rate);
  else if (rate * 60 >= 0.1)
    std::snprintf(rate_text, sizeof(rate_text), "%.1f/min", rate * 60);
  else
    std::snprintf(rate_text, sizeof(rate_text), "%.1f/h", rate * 3600);
  char line[256];
  if (total > 0) {
    const double frac = std::min(1.0, static_cast<double>(done) / total);
    char rate_eta[64] = "";
    if (timed)
      std::snprintf(rate_eta, sizeof(rate_eta), ", %s, ETA %.0fs", rate_text,
                    rate > 0 ? (total - std::min(done, total)) / rate : 0.0);
    if (tty_) {
      const int width = 30, filled = static_cast<int>(frac * width);
      std::string bar(filled, '#');
      bar.resize(width, '.');
      std::snprintf(line, sizeof(line), "\r%-22s [%s] %zu/%zu %5.1f%%%s   %s", stage.c_str(), bar.c_str(), done,
                    total, 100 * frac, rate_eta, finished ? "\n" : "");
    } else {
      std::snprintf(line, sizeof(line), "%s: %zu/%zu (%.1f%%%s)\n", stage.c_str(), done, total, 100 * frac,
                    rate_eta);
    }
  } else {
    std::snprintf(line, sizeof(line), tty_ ? "\r%-22s %zu (%s)   " : "%s: %zu (%s)\n", stage.c_str(), done,
                  rate_text);
  }
  return std::string(line);
}

ProgressCallback MakeProgress() {
  struct State {
    std::mutex mutex;
    ProgressLines lines{isatty(fileno(stderr)) != 0};
    psfm::Timer clock;
  };
  auto state = std::make_shared<State>();
  return [state](const std::string& stage, size_t done, size_t total) {
    if (GetVerbosity() == Verbosity::kQuiet) return;
    std::lock_guard<std::mutex> lock(state->mutex);
    if (const auto line = state->lines.Next(stage, done, total, state->clock.ElapsedSeconds())) {
      std::cerr << *line;
      std::cerr.flush();
    }
  };
}

}  // namespace psfm::cli
