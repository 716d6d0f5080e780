// What the incremental mapper consumes: cameras, per-image keypoint positions and the verified
// inlier matches among a subset of images. Loaded from the workspace database (any subset: a
// cluster, the WCDS set, everything) or produced directly by the synthetic block generator.
#pragma once

#include <map>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "core/types.h"
#include "features/database.h"
#include "geometry/camera.h"

namespace psfm {

struct MapperImage {
  image_t image_id = kInvalidImageId;
  camera_t camera_id = kInvalidCameraId;
  std::string name;
  std::vector<Eigen::Vector2d> keypoints;  // pixel positions, indexed by point2D_t
};

struct MapperPair {
  image_t image_id1 = kInvalidImageId;  // image_id1 < image_id2
  image_t image_id2 = kInvalidImageId;
  std::vector<FeatureMatch> matches;    // verified inliers, idx1 in image 1, idx2 in image 2
};

struct MapperInput {
  std::map<camera_t, Camera> cameras;
  std::map<image_t, MapperImage> images;
  std::vector<MapperPair> pairs;  // sorted by (image_id1, image_id2)
};

// Loads the images in `image_ids` (all images when empty) and the verified matches among them.
// Pairs with fewer than min_num_inliers matches are skipped.
MapperInput LoadMapperInput(const Database& database, const std::vector<image_t>& image_ids = {},
                            int min_num_inliers = 15);

}  // namespace psfm
