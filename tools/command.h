// Subcommand table of the psfm program. Each tools/cmd_<name>.cc registers one subcommand:
//
//   static psfm::cli::RegisterCommand reg({"map", "Reconstruct from a database", [](CLI::App& app) {
//     auto opts = std::make_shared<MapOptions>();
//     app.add_option("--database", opts->database_path, "...")->required();
//     return [opts]() { ...; return 0; };   // runner: returns the exit code
//   }});
//
// The setup function binds flags to an options struct and returns the runner; flags never
// reach library code. Library errors (psfm::InputError) are caught in main and printed, with the
// library's names of option fields replaced by the command's flags (CommandSpec::flags).
//
// Conventions of every command: `--threads N` is N worker threads, 0 (the default) = all cores;
// every option shows its default in --help; outputs and inputs are checked before any work
// (tools/output_guard.h). Exit codes: 0 success, 1 the run finished without a result (e.g. no
// model could be reconstructed), 2 bad input (command line, input files, refused outputs),
// 3 internal error (a bug: please report it).
#pragma once

#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "core/progress.h"

namespace psfm::cli {

using Runner = std::function<int()>;

struct CommandSpec {
  std::string name;
  std::string description;
  std::function<Runner(CLI::App&)> setup;
  // (text of a library error naming an option field, flag): e.g. {"SiftOptions.max_num_features",
  // "--max-features"}; the text is replaced by the flag in error messages.
  std::vector<std::pair<std::string, std::string>> flags = {};
};

// "psfm <version>" (the CMake project version).
std::string VersionString();

// The help text of --threads, identical for every command.
inline constexpr const char* kThreadsHelp = "Worker threads, 0 = all cores";

// Adds `--threads` bound to `value` (set to 0 = all cores, the convention of every command).
CLI::Option* AddThreadsOption(CLI::App& app, int* value, const std::string& what = "");

std::vector<CommandSpec>& CommandTable();

struct RegisterCommand {
  explicit RegisterCommand(CommandSpec spec) { CommandTable().push_back(std::move(spec)); }
};

// Verbosity chosen by --quiet / --verbose (global flags of the psfm program).
enum class Verbosity { kQuiet = 0, kNormal = 1, kVerbose = 2 };
Verbosity GetVerbosity();
void SetVerbosity(Verbosity v);

// Log lines on stderr (not shown with --quiet except warnings and errors).
void Info(const std::string& msg);
void Verbose(const std::string& msg);
void Warn(const std::string& msg);

// The lines of a progress display, one stage at a time (MakeProgress's logic, testable): a bar
// with count, rate and ETA on a terminal (tty), a plain line every 5 s otherwise. The finished
// line of a stage is printed once, however often the stage reports completion; a stage that
// reports again from below its total starts a new run. No rate is shown without a measured
// interval. `now` is in seconds.
class ProgressLines {
 public:
  explicit ProgressLines(bool tty) : tty_(tty) {}
  std::optional<std::string> Next(const std::string& stage, size_t done, size_t total, double now);

 private:
  struct Run {
    double start = 0;
    bool finished = false;
  };
  bool tty_;
  std::map<std::string, Run> started_;
  double last_print_ = -1e9;
};

// A progress callback that draws a bar with count, rate and ETA when stderr is a terminal, and
// prints a plain line every few seconds otherwise (CI logs). Silent with --quiet.
ProgressCallback MakeProgress();

}  // namespace psfm::cli
