// libFuzzer target: COLMAP text models (cameras.txt, images.txt, points3D.txt joined by
// kFileSeparator), ParseColmapModelText, as `psfm georef` / `compare` read them.
#include <sstream>

#include "core/check.h"
#include "fuzz/fuzz_input.h"
#include "scene/colmap_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::vector<std::string> files = psfm::fuzz::SplitFiles(data, size, 3);
  std::istringstream cameras(files[0]), images(files[1]), points(files[2]);
  try {
    const psfm::Reconstruction rec = psfm::ParseColmapModelText(cameras, images, points, "model");
    // A model that was accepted is consistent: every link resolves (the mapper relies on it).
    for (const auto& [id, pt] : rec.points3D)
      for (const auto& el : pt.track)
        if (rec.images.at(el.image_id).points2D.at(el.point2D_idx).point3D_id != id) __builtin_trap();
    for (const auto& [id, im] : rec.images)
      if (!rec.cameras.count(im.camera_id)) __builtin_trap();
  } catch (const psfm::InputError&) {
  }
  return 0;
}
