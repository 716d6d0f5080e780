// libFuzzer target: PLY point clouds (ParsePly), ASCII and binary little-endian.
#include <sstream>
#include <string>

#include "core/check.h"
#include "scene/ply.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size), std::ios::binary);
  try {
    const std::vector<psfm::PlyPoint> points = psfm::ParsePly(in, "cloud.ply");
    // Every vertex read needs at least one byte (binary) or one line (ASCII) of input.
    if (points.size() > size) __builtin_trap();
  } catch (const psfm::InputError&) {
  }
  return 0;
}
