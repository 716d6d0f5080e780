#include "testing/georef_temp_dir.h"

#include <cstdlib>
#include <filesystem>
#include <stdexcept>

namespace psfm::testing {

std::string GeorefTempDir(const std::string& tag) {
  std::string pattern = (std::filesystem::temp_directory_path() / ("psfm_" + tag + "_XXXXXX")).string();
  char* dir = mkdtemp(pattern.data());
  if (dir == nullptr) throw std::runtime_error("mkdtemp failed for " + pattern);
  return dir;
}

}  // namespace psfm::testing
