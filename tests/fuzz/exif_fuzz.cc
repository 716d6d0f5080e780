// libFuzzer target: EXIF of image files (ParseImageExif, exiv2 behind it) and the focal length
// prior derived from it.
#include <cmath>

#include "features/exif.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const psfm::ImageExif exif = psfm::ParseImageExif(data, size);  // never throws (documented)
  for (const auto& [w, h] : {std::pair{4000, 3000}, std::pair{1, 1}, std::pair{0, 0}}) {
    const auto f = psfm::FocalLengthPxFromExif(exif, w, h);
    if (f && !(std::isfinite(*f) && *f > 0)) __builtin_trap();
  }
  return 0;
}
