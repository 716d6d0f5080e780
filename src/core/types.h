// Identifiers shared by every layer, with invalid sentinels (COLMAP-compatible widths).
#pragma once

#include <cstdint>
#include <limits>

namespace psfm {

using camera_t = uint32_t;   // camera (intrinsics) id, >= 1 in a database
using image_t = uint32_t;    // image id, >= 1 in a database
using point2D_t = uint32_t;  // index of a keypoint inside its image
using point3D_t = uint64_t;  // 3D point id inside a reconstruction
using image_pair_t = uint64_t;  // COLMAP pair id, see PairId() in features/database.h

constexpr camera_t kInvalidCameraId = std::numeric_limits<camera_t>::max();
constexpr image_t kInvalidImageId = std::numeric_limits<image_t>::max();
constexpr point2D_t kInvalidPoint2DIdx = std::numeric_limits<point2D_t>::max();
constexpr point3D_t kInvalidPoint3DId = std::numeric_limits<point3D_t>::max();

}  // namespace psfm
