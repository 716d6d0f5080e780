#include "parallel/register_remaining.h"

#include <algorithm>
#include <cmath>
#include <optional>

#include "core/check.h"
#include "core/random.h"
#include "mapper/registration.h"
#include "mapper/triangulator.h"

namespace psfm {
namespace {

// 2D-3D correspondences of a new image: keypoint index -> most supported 3D point.
std::map<point2D_t, point3D_t> FindCorrespondences(const Reconstruction& rec, image_t image_id,
                                                   const PairMatches& matches) {
  std::map<point2D_t, std::map<point3D_t, int>> votes;
  for (const auto& [pair_id, pair_matches] : matches) {
    const auto [id1, id2] = PairIdToImages(pair_id);
    const bool first = id1 == image_id;
    const image_t other = first ? id2 : id1;
    auto it = rec.images.find(other);
    if (it == rec.images.end() || !it->second.registered) continue;
    for (const FeatureMatch& m : pair_matches) {
      const point2D_t own = first ? m.idx1 : m.idx2;
      const point2D_t theirs = first ? m.idx2 : m.idx1;
      if (theirs >= it->second.points2D.size() || !it->second.points2D[theirs].HasPoint3D()) continue;
      ++votes[own][it->second.points2D[theirs].point3D_id];
    }
  }
  std::map<point2D_t, point3D_t> best;
  for (const auto& [idx, by_point] : votes) {
    auto top = std::max_element(by_point.begin(), by_point.end(),
                                [](const auto& a, const auto& b) { return a.second < b.second; });
    best[idx] = top->first;
  }
  return best;
}

// Adds the image to rec with its keypoints (unlinked) if it is not there yet.
bool EnsureImage(const MatchSource& source, image_t image_id, Reconstruction* rec, std::string* why) {
  if (rec->images.count(image_id)) return true;
  const std::optional<MapperImage> data = source.ReadImage(image_id);
  if (!data) {
    *why = "image unknown to the match source";
    return false;
  }
  if (!rec->cameras.count(data->camera_id)) {
    const std::optional<Camera> camera = source.ReadCamera(data->camera_id);
    if (!camera) {
      *why = "camera unknown to the match source";
      return false;
    }
    rec->cameras[data->camera_id] = *camera;
  }
  Image image;
  image.image_id = image_id;
  image.camera_id = data->camera_id;
  image.name = data->name;
  image.points2D.resize(data->keypoints.size());
  for (size_t k = 0; k < data->keypoints.size(); ++k) image.points2D[k].xy = data->keypoints[k];
  rec->images[image_id] = std::move(image);
  return true;
}

// Resection of one image (mapper/registration.h); on success the image is registered with
// the accepted inlier observations.
bool Resect(const RegisterRemainingOptions& options, image_t image_id, const PairMatches& matches,
            Reconstruction* rec, size_t* num_observations, std::string* why) {
  Image& image = rec->images.at(image_id);
  const Camera& camera = rec->cameras.at(image.camera_id);
  std::vector<Correspondence2D3D> corrs;
  for (const auto& [idx, pid] : FindCorrespondences(*rec, image_id, matches)) {
    const Point3D& point = rec->points3D.at(pid);
    corrs.push_back(Correspondence2D3D{idx, pid, ImageToNormalized(camera, image.points2D.at(idx).xy), point.xyz,
                                       !image.points2D[idx].HasPoint3D() && !TrackHasImage(point, image_id)});
  }
  const ResectionResult resection =
      ResectImage(corrs, camera, image.points2D, options.mapper, DeriveSeed(options.seed, image_id));
  if (!resection.success) {
    *why = "resection: " + resection.reason + " < " + std::to_string(options.mapper.abs_pose_min_num_inliers);
    return false;
  }
  image.cam_from_world = resection.cam_from_world;
  image.registered = true;
  for (size_t k : resection.accepted) {
    AddObservation(rec, corrs[k].point3D_id, {image_id, corrs[k].idx});
    ++*num_observations;
  }
  return true;
}

TriangulationView View(const Reconstruction& rec, const Image& image, point2D_t idx) {
  const Camera& camera = rec.cameras.at(image.camera_id);
  const Eigen::Vector2d& xy = image.points2D[idx].xy;
  return TriangulationView{image.cam_from_world, &camera, xy, ImageToNormalized(camera, xy)};
}

// Two-view triangulation (mapper/triangulator.h) of the new image's matches whose keypoints
// are both still free.
size_t TriangulateFree(const RegisterRemainingOptions& options, image_t image_id, const PairMatches& matches,
                       Reconstruction* rec) {
  size_t added = 0;
  for (const auto& [pair_id, pair_matches] : matches) {
    const auto [id1, id2] = PairIdToImages(pair_id);
    const image_t other = id1 == image_id ? id2 : id1;
    auto it = rec->images.find(other);
    if (it == rec->images.end() || !it->second.registered) continue;
    const Image& a = rec->images.at(id1);
    const Image& b = rec->images.at(id2);
    for (const FeatureMatch& m : pair_matches) {
      if (m.idx1 >= a.points2D.size() || m.idx2 >= b.points2D.size()) continue;
      if (a.points2D[m.idx1].HasPoint3D() || b.points2D[m.idx2].HasPoint3D()) continue;
      const auto xyz = TriangulatePair(View(*rec, a, m.idx1), View(*rec, b, m.idx2), options.mapper);
      if (!xyz) continue;
      AddPoint3D(rec, *xyz, {{id1, m.idx1}, {id2, m.idx2}});
      ++added;
    }
  }
  return added;
}

}  // namespace

void RegisterRemainingOptions::Check() const {
  mapper.Check();
  if (max_passes < 1) throw InputError("register_remaining.max_passes must be >= 1");
}

RegisterRemainingReport RegisterRemainingImages(const MatchSource& source, const std::vector<image_t>& candidates,
                                                const RegisterRemainingOptions& options, Reconstruction* rec) {
  options.Check();
  RegisterRemainingReport report;
  for (int pass = 0; pass < options.max_passes; ++pass) {
    bool progress = false;
    for (image_t image_id : candidates) {
      auto it = rec->images.find(image_id);
      if (it != rec->images.end() && it->second.registered) continue;
      std::string why;
      if (!EnsureImage(source, image_id, rec, &why)) {
        report.failed[image_id] = why;
        continue;
      }
      const PairMatches matches = source.MatchesBetween({image_id}, RegisteredImageIds(*rec));
      if (!Resect(options, image_id, matches, rec, &report.num_new_observations, &why)) {
        report.failed[image_id] = why;
        continue;
      }
      report.failed.erase(image_id);
      report.registered.push_back(image_id);
      report.num_new_points += TriangulateFree(options, image_id, matches, rec);
      progress = true;
    }
    if (!progress) break;
  }
  // Images that never registered are not left as unregistered shells in the model.
  for (const auto& [image_id, why] : report.failed) {
    auto it = rec->images.find(image_id);
    if (it != rec->images.end() && !it->second.registered && it->second.NumPoints3D() == 0) rec->images.erase(it);
  }
  return report;
}

}  // namespace psfm
