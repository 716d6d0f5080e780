#include "parallel/register_remaining.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <sstream>

#include "core/check.h"
#include "core/random.h"
#include "geometry/absolute_pose.h"
#include "geometry/pixel_threshold.h"
#include "geometry/triangulation.h"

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

// Resection of one image; on success the image is registered with its inlier observations.
bool Resect(const RegisterRemainingOptions& options, image_t image_id, const PairMatches& matches,
            Reconstruction* rec, size_t* num_observations, std::string* why) {
  Image& image = rec->images.at(image_id);
  const Camera& camera = rec->cameras.at(image.camera_id);
  const std::map<point2D_t, point3D_t> corr = FindCorrespondences(*rec, image_id, matches);
  const int min_num_inliers = options.mapper.abs_pose_min_num_inliers;
  if (static_cast<int>(corr.size()) < min_num_inliers) {
    std::ostringstream s;
    s << "resection: " << corr.size() << " 2D-3D correspondences < " << min_num_inliers;
    *why = s.str();
    return false;
  }
  std::vector<Eigen::Vector3d> bearings, points;
  std::vector<std::pair<point2D_t, point3D_t>> items(corr.begin(), corr.end());
  for (const auto& [idx, pid] : items) {
    bearings.push_back(ImageToBearing(camera, image.points2D.at(idx).xy));
    points.push_back(rec->points3D.at(pid).xyz);
  }
  RansacOptions ransac;
  ransac.max_error = PixelsToNormalized(options.mapper.abs_pose_max_error_px, camera);
  ransac.seed = DeriveSeed(options.seed, image_id);
  const AbsolutePoseReport pose = EstimateAbsolutePose(bearings, points, ransac);
  if (!pose.success || static_cast<int>(pose.num_inliers) < min_num_inliers) {
    std::ostringstream s;
    s << "resection: " << pose.num_inliers << " inliers of " << items.size() << " < " << min_num_inliers;
    *why = s.str();
    return false;
  }
  image.cam_from_world = pose.cam_from_world;
  image.registered = true;
  for (size_t k = 0; k < items.size(); ++k) {
    if (!pose.inlier_mask[k] || TrackHasImage(rec->points3D.at(items[k].second), image_id)) continue;
    AddObservation(rec, items[k].second, {image_id, items[k].first});
    ++*num_observations;
  }
  return true;
}

// Two-view triangulation of the new image's matches whose keypoints are both still free.
size_t TriangulateFree(const RegisterRemainingOptions& options, image_t image_id, const PairMatches& matches,
                       Reconstruction* rec) {
  TriangulationOptions tri;
  tri.min_angle_deg = options.mapper.filter_min_tri_angle_deg;
  size_t added = 0;
  for (const auto& [pair_id, pair_matches] : matches) {
    const auto [id1, id2] = PairIdToImages(pair_id);
    const image_t other = id1 == image_id ? id2 : id1;
    auto it = rec->images.find(other);
    if (it == rec->images.end() || !it->second.registered) continue;
    const Image& a = rec->images.at(id1);
    const Image& b = rec->images.at(id2);
    const Camera& ca = rec->cameras.at(a.camera_id);
    const Camera& cb = rec->cameras.at(b.camera_id);
    tri.max_error_normalized = PixelsToNormalized(options.mapper.tri_max_error_px, ca, cb);
    for (const FeatureMatch& m : pair_matches) {
      if (m.idx1 >= a.points2D.size() || m.idx2 >= b.points2D.size()) continue;
      if (a.points2D[m.idx1].HasPoint3D() || b.points2D[m.idx2].HasPoint3D()) continue;
      const auto xyz = TriangulatePoint({a.cam_from_world, b.cam_from_world},
                                        {ImageToNormalized(ca, a.points2D[m.idx1].xy),
                                         ImageToNormalized(cb, b.points2D[m.idx2].xy)},
                                        tri);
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
