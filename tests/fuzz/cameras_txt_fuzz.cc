// libFuzzer target: COLMAP cameras.txt as read by `psfm extract --camera-file` (ParseCamerasText).
#include <sstream>
#include <string>

#include "core/check.h"
#include "features/image_reader.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  try {
    for (const psfm::Camera& camera : psfm::ParseCamerasText(in, "cameras.txt"))
      if (camera.width <= 0 || camera.height <= 0) __builtin_trap();  // the parser promises positive sizes
  } catch (const psfm::InputError&) {
  }
  return 0;
}
