// libFuzzer target: OpenDroneMap gcp_list.txt (ParseGcpList).
#include <cmath>
#include <sstream>
#include <string>

#include "core/check.h"
#include "georef/gcp.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  try {
    const psfm::GcpList gcps = psfm::ParseGcpList(in, "gcp_list.txt");
    // Promised by the parser: a CRS line, at least one point, finite coordinates, unique names.
    if (gcps.crs.empty() || gcps.points.empty()) __builtin_trap();
    for (const auto& p : gcps.points) {
      if (!p.xyz.allFinite() || p.observations.empty()) __builtin_trap();
      if (gcps.points[gcps.Find(p.name)].name != p.name) __builtin_trap();
      for (const auto& o : p.observations)
        if (!o.xy.allFinite() || o.image_name.empty()) __builtin_trap();
    }
  } catch (const psfm::InputError&) {
  }
  return 0;
}
