// libFuzzer target: control-point name lists (ParseControlList, `--control`).
#include <set>
#include <sstream>
#include <string>

#include "core/check.h"
#include "georef/gcp.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  try {
    const std::vector<std::string> names = psfm::ParseControlList(in, "control.txt");
    // Promised: non-empty, no whitespace inside, no duplicates.
    const std::set<std::string> unique(names.begin(), names.end());
    if (unique.size() != names.size()) __builtin_trap();
    for (const auto& n : names)
      if (n.empty() || n.find_first_of(" \t") != std::string::npos) __builtin_trap();
  } catch (const psfm::InputError&) {
  }
  return 0;
}
