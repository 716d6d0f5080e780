// A synthetic track-level block written into a fresh database under a fresh temp folder, for
// the jobs and pipeline tests of the parallel layer.
#pragma once

#include <string>

#include "synth/synthetic_block.h"

namespace psfm::testing {

struct ParallelWorkspace {
  std::string dir;            // fresh temp folder (removed by RemoveParallelWorkspace)
  std::string database_path;  // <dir>/database.db with the block
  SyntheticBlock block;
};

// Generates the block and writes it to <fresh temp dir>/database.db. `tag` names the folder.
ParallelWorkspace MakeParallelWorkspace(const SyntheticBlockOptions& options, const std::string& tag);
void RemoveParallelWorkspace(const ParallelWorkspace& workspace);

}  // namespace psfm::testing
