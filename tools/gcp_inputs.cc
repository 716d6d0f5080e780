#include "tools/gcp_inputs.h"

#include "tools/output_guard.h"

namespace psfm::cli {

GcpInputs ReadGcpInputs(const std::string& gcp_path, const std::string& control_path) {
  GcpInputs in;
  if (gcp_path.empty()) return in;
  RequireInputFile("--gcps", gcp_path);
  in.gcps = ReadGcpList(gcp_path);
  if (!control_path.empty()) {
    RequireInputFile("--control", control_path);
    in.control = ReadControlList(control_path);
  }
  return in;
}

}  // namespace psfm::cli
