// Fresh temporary folders for tests that write files.
#pragma once

#include <string>

namespace psfm::testing {

// A new, empty folder (mkdtemp under the system temp dir) named psfm_<tag>_XXXXXX; the caller
// removes it.
std::string GeorefTempDir(const std::string& tag);

}  // namespace psfm::testing
