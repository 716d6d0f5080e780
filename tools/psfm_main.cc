// psfm: parallel Structure-from-Motion for UAV images (WCDS global model + normalized-cut
// clusters). One binary, one subcommand per stage; see `psfm --help`.
//
// Exit codes: 0 success; 1 the run finished without a result (no model, alignment failed, nothing
// extracted); 2 bad input (command line, input files, an output psfm refuses to replace or cannot
// write); 3 internal error (a bug).
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <iostream>

#include "core/check.h"
#include "tools/command.h"

namespace {

using psfm::cli::CommandSpec;

std::string CommandList(const std::vector<CommandSpec>& table) {
  std::string s;
  for (const CommandSpec& spec : table) {
    char line[256];
    std::snprintf(line, sizeof(line), "  %-12s %s\n", spec.name.c_str(), spec.description.c_str());
    s += line;
  }
  return s;
}

// The library's names of option fields replaced by the command's flags.
std::string InUserWords(std::string msg, const CommandSpec& spec) {
  for (const auto& [field, flag] : spec.flags) {
    for (size_t at = msg.find(field); at != std::string::npos; at = msg.find(field, at + flag.size()))
      msg.replace(at, field.size(), flag);
  }
  return msg;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace psfm::cli;
  auto& table = CommandTable();
  std::sort(table.begin(), table.end(), [](const CommandSpec& a, const CommandSpec& b) { return a.name < b.name; });
  CLI::App app{
      "psfm — parallel Structure from Motion for UAV images (WCDS global model, normalized-cut clusters,\n"
      "parallel incremental reconstruction and merging).\n"
      "Typical run:  psfm synth --output demo && psfm reconstruct --images demo/images --output demo/out\n"
      "Exit codes: 0 success, 1 finished without a result, 2 bad input, 3 internal error."};
  app.require_subcommand(1);
  app.set_version_flag("--version", VersionString(), "Print the version and exit");
  // Every option of every command shows its default in --help.
  app.option_defaults()->always_capture_default();
  bool quiet = false, verbose = false;
  app.add_flag("-q,--quiet", quiet, "Only print warnings, errors and the final summary");
  app.add_flag("-v,--verbose", verbose, "Print details of every stage");
  std::vector<std::pair<CLI::App*, Runner>> runners;
  for (auto& spec : table) {
    CLI::App* sub = app.add_subcommand(spec.name, spec.description);
    runners.emplace_back(sub, spec.setup(*sub));
  }
  // The first word that is not a global flag must be a command.
  bool has_command = false;
  for (int i = 1; i < argc; ++i) {
    const std::string word = argv[i];
    if (!word.empty() && word[0] == '-') continue;
    const bool known = std::any_of(table.begin(), table.end(), [&](const CommandSpec& s) { return s.name == word; });
    if (!known) {
      std::cerr << "psfm: unknown command '" << word << "'. Commands:\n" << CommandList(table)
                << "Run `psfm COMMAND --help` for its options.\n";
      return 2;
    }
    has_command = true;
    break;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    if (!has_command) {
      std::cerr << "psfm: a command is required. Commands:\n" << CommandList(table)
                << "Run `psfm COMMAND --help` for its options, `psfm --version` for the version.\n";
      return 2;
    }
    app.exit(e);
    return 2;
  }
  SetVerbosity(quiet ? Verbosity::kQuiet : verbose ? Verbosity::kVerbose : Verbosity::kNormal);
  for (size_t k = 0; k < runners.size(); ++k) {
    auto& [sub, run] = runners[k];
    if (!sub->parsed()) continue;
    const std::string name = "psfm " + sub->get_name();
    try {
      return run();
    } catch (const psfm::InputError& e) {
      std::cerr << name << ": error: " << InUserWords(e.what(), table[k]) << "\n";
      return 2;
    } catch (const std::filesystem::filesystem_error& e) {
      // A file or folder the command could not read or write: bad input, with the path.
      std::cerr << name << ": error: " << e.code().message();
      if (!e.path1().empty()) std::cerr << ": '" << e.path1().string() << "'";
      if (!e.path2().empty()) std::cerr << " -> '" << e.path2().string() << "'";
      std::cerr << " (" << e.what() << ")\n";
      return 2;
    } catch (const std::exception& e) {
      std::cerr << name << ": internal error: " << e.what() << "\n";
      return 3;
    }
  }
  return 2;
}
