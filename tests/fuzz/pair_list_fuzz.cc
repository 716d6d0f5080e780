// libFuzzer target: image pair lists (ParseImagePairs, `psfm match --pairs`), against a fixed
// set of image names.
#include <map>
#include <set>
#include <sstream>
#include <string>

#include "core/check.h"
#include "features/pairs_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::map<std::string, psfm::image_t> kNames = {
      {"a.jpg", 1}, {"b.jpg", 2}, {"c.jpg", 3}, {"dir/d.JPG", 4}, {"e", 5}};
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  try {
    const psfm::ImagePairList pairs = psfm::ParseImagePairs(in, "pairs.txt", kNames);
    // Promised: no self pairs, no duplicates in either order, only known ids.
    std::set<std::pair<psfm::image_t, psfm::image_t>> seen;
    for (const auto& [a, b] : pairs) {
      if (a == b || a < 1 || a > 5 || b < 1 || b > 5) __builtin_trap();
      if (!seen.insert(std::minmax(a, b)).second) __builtin_trap();
    }
  } catch (const psfm::InputError&) {
  }
  return 0;
}
