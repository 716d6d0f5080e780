#include "mapper/registration.h"

#include <algorithm>
#include <map>

#include "core/check.h"
#include "core/random.h"
#include "geometry/absolute_pose.h"
#include "geometry/pixel_threshold.h"
#include "mapper/next_view_policy.h"

namespace psfm {

std::vector<image_t> RankNextImages(const MapperState& s, const IncrementalMapperOptions& options) {
  const int min_visible = options.min_num_visible_to_try > 0 ? options.min_num_visible_to_try
                                                             : options.abs_pose_min_num_inliers;
  const NextViewScore score = FindNextViewPolicy(options.next_view_policy);
  PSFM_CHECK_MSG(score, "next_view_policy " << options.next_view_policy);  // Check() names it first
  std::vector<std::pair<double, image_t>> scored;
  const std::vector<image_t>& ids = s.graph->ImageIds();
  for (size_t i = 0; i < ids.size(); ++i) {
    if (s.used[i] || s.rec.images.at(ids[i]).registered) continue;
    if (s.num_visible[i] < min_visible || s.num_reg_trials[i] >= options.max_reg_trials) continue;
    if (s.num_reg_trials[i] > 0 && s.num_visible[i] < 1.2 * s.visible_at_last_failure[i]) continue;
    scored.emplace_back(score(s, ids[i]), ids[i]);
  }
  std::sort(scored.begin(), scored.end(), [](const auto& x, const auto& y) {
    return x.first != y.first ? x.first > y.first : x.second < y.second;
  });
  std::vector<image_t> out;
  for (const auto& [score, id] : scored) out.push_back(id);
  return out;
}

ResectionResult ResectImage(const std::vector<Correspondence2D3D>& corrs, const Camera& camera,
                            const std::vector<Point2D>& points2D, const IncrementalMapperOptions& options,
                            uint64_t seed) {
  ResectionResult result;
  if (static_cast<int>(corrs.size()) < options.abs_pose_min_num_inliers) {
    result.reason = "too few 2D-3D correspondences (" + std::to_string(corrs.size()) + ")";
    return result;
  }
  std::vector<Eigen::Vector3d> bearings, points;
  bearings.reserve(corrs.size());
  points.reserve(corrs.size());
  for (const Correspondence2D3D& c : corrs) {
    bearings.push_back(c.normalized.homogeneous().normalized());
    points.push_back(c.xyz);
  }
  RansacOptions ransac;
  ransac.max_error = PixelsToNormalized(options.abs_pose_max_error_px, camera);
  ransac.seed = seed;
  const AbsolutePoseReport pose = EstimateAbsolutePose(bearings, points, ransac);
  result.num_inliers = pose.num_inliers;
  if (!pose.success || static_cast<int>(pose.num_inliers) < options.abs_pose_min_num_inliers) {
    result.reason = "absolute pose failed (" + std::to_string(pose.num_inliers) + " inliers of " +
                    std::to_string(corrs.size()) + ")";
    return result;
  }
  result.success = true;
  result.cam_from_world = pose.cam_from_world;
  // Keep, per feature and per point, the inlier with the smallest reprojection error.
  std::vector<std::pair<double, size_t>> inliers;
  for (size_t k = 0; k < corrs.size(); ++k) {
    if (!pose.inlier_mask[k]) continue;
    const double e = ReprojectionErrorPx(camera, pose.cam_from_world, points2D[corrs[k].idx].xy, corrs[k].xyz);
    if (e <= options.abs_pose_max_error_px) inliers.emplace_back(e, k);
  }
  std::sort(inliers.begin(), inliers.end());
  std::set<point2D_t> used_features;
  std::set<point3D_t> used_points;
  for (const auto& [e, k] : inliers) {
    const Correspondence2D3D& c = corrs[k];
    if (!c.available || used_features.count(c.idx) || used_points.count(c.point3D_id)) continue;
    used_features.insert(c.idx);
    used_points.insert(c.point3D_id);
    result.accepted.push_back(k);
  }
  return result;
}

namespace {

// Every (feature of the image, 3D point of a matched feature in a registered image), unique.
std::vector<Correspondence2D3D> Collect2D3D(const MapperState& s, image_t image_id) {
  std::vector<Correspondence2D3D> out;
  const Image& image = s.rec.images.at(image_id);
  std::vector<point3D_t> seen;
  for (point2D_t k = 0; k < image.points2D.size(); ++k) {
    seen.clear();
    for (const TrackElement& c : s.graph->FindCorrespondences(image_id, k)) {
      const Image& other = s.rec.images.at(c.image_id);
      if (!other.registered) continue;
      const point3D_t pid = other.points2D[c.point2D_idx].point3D_id;
      if (pid == kInvalidPoint3DId || std::find(seen.begin(), seen.end(), pid) != seen.end()) continue;
      seen.push_back(pid);
      out.push_back(Correspondence2D3D{k, pid, Normalized(s, image_id, k), s.rec.points3D.at(pid).xyz,
                                       !image.points2D[k].HasPoint3D()});
    }
  }
  return out;
}

}  // namespace

RegistrationReport RegisterNextImage(image_t image_id, const IncrementalMapperOptions& options, MapperState* s) {
  RegistrationReport report;
  const size_t index = s->graph->ImageIndex(image_id);
  const std::vector<Correspondence2D3D> corrs = Collect2D3D(*s, image_id);
  report.num_correspondences = corrs.size();
  const Image& image = s->rec.images.at(image_id);
  const uint64_t seed = DeriveSeed(options.seed, (static_cast<uint64_t>(image_id) << 8) + s->num_reg_trials[index]);
  const ResectionResult resection = ResectImage(corrs, s->rec.cameras.at(image.camera_id), image.points2D, options, seed);
  report.num_inliers = resection.num_inliers;
  if (!resection.success) {
    ++s->num_reg_trials[index];
    s->visible_at_last_failure[index] = s->num_visible[index];
    report.reason = resection.reason;
    return report;
  }
  RegisterImagePose(s, image_id, resection.cam_from_world);
  for (size_t k : resection.accepted) {
    AddPointObservation(s, corrs[k].point3D_id, TrackElement{image_id, corrs[k].idx});
    ++report.num_observations;
  }
  report.success = true;
  return report;
}

}  // namespace psfm
