// Invariant checks: a broken invariant is a programming error, reported with file and line.
// Bad user input is reported with an exception naming the field or file instead (the style
// guide ../shared/STYLE.md, beside the repository: "Options, reports, errors").
#pragma once

#include <sstream>
#include <stdexcept>
#include <string>

namespace psfm {

// Thrown for broken invariants (PSFM_CHECK); carries "file:line: condition".
class CheckError : public std::logic_error {
 public:
  using std::logic_error::logic_error;
};

// Thrown for bad options or input (a missing file, a malformed line, an unknown value).
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

[[noreturn]] inline void CheckFailed(const char* file, int line, const char* cond, const std::string& msg) {
  std::ostringstream s;
  s << file << ":" << line << ": check failed: " << cond;
  if (!msg.empty()) s << " (" << msg << ")";
  throw CheckError(s.str());
}

}  // namespace psfm

#define PSFM_CHECK(cond) \
  do { if (!(cond)) ::psfm::CheckFailed(__FILE__, __LINE__, #cond, ""); } while (0)
#define PSFM_CHECK_MSG(cond, msg)                                                    \
  do {                                                                              \
    if (!(cond)) {                                                                  \
      std::ostringstream psfm_check_s_;                                             \
      psfm_check_s_ << msg;                                                         \
      ::psfm::CheckFailed(__FILE__, __LINE__, #cond, psfm_check_s_.str());          \
    }                                                                               \
  } while (0)
