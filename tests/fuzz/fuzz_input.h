// Helpers shared by the libFuzzer targets (tests/fuzz/*_fuzz.cc, built with -DPSFM_FUZZ=ON).
//
// A target fails (crash report) on a sanitizer error, a hang, or any exception other than
// psfm::InputError escaping the parser: bad input must be reported as InputError (exit 2 in
// the CLI), never as a crash or an "internal error".
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace psfm::fuzz {

// Separator between the files of a multi-file input (e.g. cameras / images / points3D of a
// COLMAP model); seed files are the files' contents joined by it.
inline constexpr const char kFileSeparator[] = "\n%%psfm-file%%\n";

// Splits the input into exactly `n` parts at the first n - 1 separators (missing parts are
// empty; the last part keeps any further separators).
inline std::vector<std::string> SplitFiles(const uint8_t* data, size_t size, size_t n) {
  const std::string all(reinterpret_cast<const char*>(data), size);
  const std::string sep(kFileSeparator);
  std::vector<std::string> parts;
  size_t begin = 0;
  while (parts.size() + 1 < n) {
    const size_t end = all.find(sep, begin);
    if (end == std::string::npos) break;
    parts.push_back(all.substr(begin, end - begin));
    begin = end + sep.size();
  }
  parts.push_back(all.substr(std::min(begin, all.size())));
  parts.resize(n);
  return parts;
}

}  // namespace psfm::fuzz
