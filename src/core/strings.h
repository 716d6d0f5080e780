// Small string helpers shared by the text-file parsers.
#pragma once

#include <string>

namespace psfm {

// s without leading and trailing spaces, tabs, CR and LF.
inline std::string Trim(const std::string& s) {
  const size_t b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  const size_t e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

}  // namespace psfm
