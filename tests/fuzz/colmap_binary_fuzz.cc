// libFuzzer target: COLMAP binary models (cameras.bin, images.bin, points3D.bin joined by
// kFileSeparator), ParseColmapModelBinary, as `psfm georef` / `compare` read them.
#include "core/check.h"
#include "fuzz/fuzz_input.h"
#include "scene/colmap_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::vector<std::string> files = psfm::fuzz::SplitFiles(data, size, 3);
  try {
    const psfm::Reconstruction rec = psfm::ParseColmapModelBinary(files[0], files[1], files[2], "model");
    for (const auto& [id, pt] : rec.points3D)
      for (const auto& el : pt.track)
        if (rec.images.at(el.image_id).points2D.at(el.point2D_idx).point3D_id != id) __builtin_trap();
    for (const auto& [id, im] : rec.images)
      if (!rec.cameras.count(im.camera_id)) __builtin_trap();
  } catch (const psfm::InputError&) {
  }
  return 0;
}
