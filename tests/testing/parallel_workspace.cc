#include "testing/parallel_workspace.h"

#include <unistd.h>

#include <filesystem>

#include <gtest/gtest.h>

#include "features/database.h"

namespace psfm::testing {

ParallelWorkspace MakeParallelWorkspace(const SyntheticBlockOptions& options, const std::string& tag) {
  ParallelWorkspace ws;
  ws.dir = ::testing::TempDir() + "/psfm_parallel_" + tag + "_" + std::to_string(getpid());
  std::filesystem::remove_all(ws.dir);
  std::filesystem::create_directories(ws.dir);
  ws.database_path = ws.dir + "/database.db";
  ws.block = GenerateSyntheticBlock(options);
  Database database(ws.database_path);
  WriteSyntheticBlockToDatabase(ws.block, &database);
  return ws;
}

void RemoveParallelWorkspace(const ParallelWorkspace& ws) { std::filesystem::remove_all(ws.dir); }

}  // namespace psfm::testing
