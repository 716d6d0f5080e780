#include "scene/mapper_input.h"

#include <algorithm>
#include <set>
#include <string>

#include "core/check.h"

namespace psfm {

MapperInput LoadMapperInput(const Database& database, const std::vector<image_t>& image_ids, int min_num_inliers) {
  MapperInput input;
  std::set<image_t> wanted(image_ids.begin(), image_ids.end());
  std::set<camera_t> used_cameras;
  for (const ImageRecord& record : database.ReadAllImages()) {
    if (!wanted.empty() && wanted.count(record.image_id) == 0) continue;
    MapperImage image;
    image.image_id = record.image_id;
    image.camera_id = record.camera_id;
    image.name = record.name;
    const std::vector<Keypoint> keypoints = database.ReadKeypoints(record.image_id);
    image.keypoints.reserve(keypoints.size());
    for (const Keypoint& kp : keypoints) image.keypoints.emplace_back(kp.x, kp.y);
    used_cameras.insert(record.camera_id);
    input.images[record.image_id] = std::move(image);
  }
  for (image_t id : wanted)
    if (input.images.count(id) == 0)
      throw InputError(database.path() + ": image id " + std::to_string(id) + " is not in the database");
  for (const Camera& camera : database.ReadAllCameras())
    if (used_cameras.count(camera.camera_id)) input.cameras[camera.camera_id] = camera;
  for (camera_t id : used_cameras)
    if (input.cameras.count(id) == 0)
      throw InputError(database.path() + ": camera id " + std::to_string(id) + " of an image is not in the database");

  std::vector<image_t> ids;
  for (const auto& kv : input.images) ids.push_back(kv.first);
  for (auto& [pair_id, matches] : database.ReadInlierMatchesAmong(ids)) {
    if (static_cast<int>(matches.size()) < min_num_inliers) continue;
    const auto [a, b] = PairIdToImages(pair_id);
    if (input.images.count(a) == 0 || input.images.count(b) == 0) continue;
    const size_t na = input.images.at(a).keypoints.size(), nb = input.images.at(b).keypoints.size();
    for (const FeatureMatch& m : matches)
      if (m.idx1 >= na || m.idx2 >= nb)
        throw InputError(database.path() + ": two_view_geometries of pair (" + std::to_string(a) + ", " +
                         std::to_string(b) + ") has a keypoint index out of range");
    MapperPair pair;
    pair.image_id1 = a;
    pair.image_id2 = b;
    pair.matches = std::move(matches);
    input.pairs.push_back(std::move(pair));
  }
  std::sort(input.pairs.begin(), input.pairs.end(), [](const MapperPair& x, const MapperPair& y) {
    return x.image_id1 != y.image_id1 ? x.image_id1 < y.image_id1 : x.image_id2 < y.image_id2;
  });
  return input;
}

}  // namespace psfm
