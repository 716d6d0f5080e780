// Subcommand table of the psfm program. Each tools/cmd_<name>.cc registers one subcommand:
//
//   static psfm::cli::RegisterCommand reg({"map", "Reconstruct from a database", [](CLI::App& app) {
//     auto opts = std::make_shared<MapOptions>();
//     app.add_option("--database", opts->database_path, "...")->required();
//     return [opts]() { ...; return 0; };   // runner: returns the exit code
//   }});
//
// The setup function binds flags to an options struct and returns the runner; flags never
// reach library code. Library errors (psfm::InputError) are caught in main and printed.
#pragma once

#include <functional>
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
};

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

// A progress callback that draws a bar with count, rate and ETA when stderr is a terminal, and
// prints a plain line every few seconds otherwise (CI logs). Silent with --quiet.
ProgressCallback MakeProgress();

}  // namespace psfm::cli
