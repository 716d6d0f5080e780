// The GCP inputs of `psfm georef` and `psfm reconstruct`: --gcps and --control, each checked
// readable (output_guard.h) before it is parsed.
#pragma once

#include <string>
#include <vector>

#include "georef/gcp.h"

namespace psfm::cli {

struct GcpInputs {
  GcpList gcps;
  std::vector<std::string> control;  // names from --control; empty without it
};

// Reads the GCP list (nothing if gcp_path is empty) and, if control_path is not empty, the
// control-point names. Throws InputError naming the flag for a missing or unreadable file.
GcpInputs ReadGcpInputs(const std::string& gcp_path, const std::string& control_path);

}  // namespace psfm::cli
