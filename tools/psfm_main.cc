// psfm: parallel Structure-from-Motion for UAV images (WCDS global model + normalized-cut
// clusters). One binary, one subcommand per stage; see `psfm --help`.
#include <algorithm>
#include <cstdio>
#include <exception>
#include <iostream>

#include "core/check.h"
#include "tools/command.h"

int main(int argc, char** argv) {
  using namespace psfm::cli;
  CLI::App app{
      "psfm — parallel Structure from Motion for UAV images (WCDS global model, normalized-cut clusters,\n"
      "parallel incremental reconstruction and merging).\n"
      "Typical run:  psfm synth --output demo && psfm reconstruct --images demo/images --output demo/out"};
  app.require_subcommand(1);
  bool quiet = false, verbose = false;
  app.add_flag("-q,--quiet", quiet, "Only print warnings, errors and the final summary");
  app.add_flag("-v,--verbose", verbose, "Print details of every stage");
  auto& table = CommandTable();
  std::sort(table.begin(), table.end(), [](const CommandSpec& a, const CommandSpec& b) { return a.name < b.name; });
  std::vector<std::pair<CLI::App*, Runner>> runners;
  for (auto& spec : table) {
    CLI::App* sub = app.add_subcommand(spec.name, spec.description);
    runners.emplace_back(sub, spec.setup(*sub));
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  SetVerbosity(quiet ? Verbosity::kQuiet : verbose ? Verbosity::kVerbose : Verbosity::kNormal);
  for (auto& [sub, run] : runners) {
    if (!sub->parsed()) continue;
    try {
      return run();
    } catch (const psfm::InputError& e) {
      std::cerr << "psfm " << sub->get_name() << ": error: " << e.what() << "\n";
      return 2;
    } catch (const std::exception& e) {
      std::cerr << "psfm " << sub->get_name() << ": internal error: " << e.what() << "\n";
      return 3;
    }
  }
  return 1;
}
