#include "parallel/merging.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <set>
#include <sstream>

#include "core/check.h"
#include "core/random.h"
#include "core/timer.h"
#include "geometry/similarity.h"
#include "parallel/bidirectional_error.h"

namespace psfm {

void AlignmentOptions::Check() const {
  if (!(max_error_px > 0)) throw InputError("alignment.max_error_px must be > 0");
  if (min_common_points < 3) throw InputError("alignment.min_common_points must be >= 3");
  if (min_inliers < 3) throw InputError("alignment.min_inliers must be >= 3");
  if (!(min_inlier_ratio > 0 && min_inlier_ratio <= 1)) throw InputError("alignment.min_inlier_ratio must be in (0, 1]");
  if (max_iterations < 1) throw InputError("alignment.max_iterations must be >= 1");
  if (max_correspondences < 0) throw InputError("alignment.max_correspondences must be >= 0");
}

void MergeOptions::Check() const {
  alignment.Check();
  register_remaining.Check();
  self_calibration.Check();
  if (!(filter_max_reproj_error_px > 0)) throw InputError("merge.filter_max_reproj_error_px must be > 0");
}

AlignmentReport AlignModels(const Reconstruction& source, const Reconstruction& reference,
                            const std::vector<CommonPoint>& common, const AlignmentOptions& options) {
  options.Check();
  AlignmentReport report;
  report.num_common_points = common.size();
  if (static_cast<int>(common.size()) < options.min_common_points) {
    std::ostringstream s;
    s << common.size() << " common 3D points < " << options.min_common_points;
    report.message = s.str();
    return report;
  }
  // RANSAC on the most-voted pairs (ties keep the id order of `common`).
  std::vector<CommonPoint> selected = common;
  if (options.max_correspondences > 0 && selected.size() > static_cast<size_t>(options.max_correspondences)) {
    std::stable_sort(selected.begin(), selected.end(),
                     [](const CommonPoint& a, const CommonPoint& b) { return a.num_votes > b.num_votes; });
    selected.resize(options.max_correspondences);
  }
  const BidirectionalReprojectionError sample_error(source, reference, selected);
  RansacOptions ransac;
  ransac.max_error = options.max_error_px;
  ransac.min_inlier_ratio = options.min_inlier_ratio;
  ransac.max_iterations = options.max_iterations;
  ransac.seed = options.seed;
  const RansacReport<Sim3d> fit = EstimateSim3dRansac(sample_error.source_points(), sample_error.reference_points(),
                                                       ransac, sample_error.AsResidual());
  if (!fit.success) {
    report.message = "similarity RANSAC found no model";
    return report;
  }
  // Inliers among all common pairs under the final estimate.
  const BidirectionalReprojectionError all_error(source, reference, common);
  const double max_sq = options.max_error_px * options.max_error_px;
  std::vector<CommonPoint> inliers;
  double sum_sq = 0;
  for (size_t i = 0; i < common.size(); ++i) {
    const double r2 = all_error.SquaredError(fit.model, i);
    if (r2 > max_sq) continue;
    inliers.push_back(common[i]);
    sum_sq += r2;
  }
  report.num_inliers = inliers.size();
  report.rms_error_px = inliers.empty() ? 0 : std::sqrt(sum_sq / inliers.size());
  report.ref_from_source = fit.model;
  report.inliers = UniqueCommonPoints(inliers);
  if (static_cast<int>(report.inliers.size()) < options.min_inliers) {
    std::ostringstream s;
    s << report.inliers.size() << " similarity inliers < " << options.min_inliers;
    report.message = s.str();
    return report;
  }
  report.success = true;
  return report;
}

namespace {

std::vector<point3D_t> SortedPointIds(const Reconstruction& rec) {
  std::vector<point3D_t> ids;
  ids.reserve(rec.points3D.size());
  for (const auto& kv : rec.points3D) ids.push_back(kv.first);
  std::sort(ids.begin(), ids.end());
  return ids;
}

bool TrackHasImage(const Point3D& point, image_t image_id) {
  for (const TrackElement& el : point.track)
    if (el.image_id == image_id) return true;
  return false;
}

// Adds the source's registered images that the reference does not have registered yet.
size_t AddNewImages(const Reconstruction& source, const Sim3d& ref_from_source, Reconstruction* reference) {
  for (const auto& [camera_id, camera] : source.cameras) reference->cameras.emplace(camera_id, camera);
  size_t added = 0;
  for (const auto& [image_id, image] : source.images) {
    if (!image.registered) continue;
    auto it = reference->images.find(image_id);
    if (it != reference->images.end() && it->second.registered) continue;
    PSFM_CHECK(it == reference->images.end() || it->second.NumPoints3D() == 0);
    Image copy = image;
    copy.cam_from_world = TransformPose(ref_from_source, image.cam_from_world);
    for (Point2D& p : copy.points2D) p.point3D_id = kInvalidPoint3DId;
    reference->images[image_id] = std::move(copy);
    ++added;
  }
  return added;
}

}  // namespace

FuseStats FuseModel(const Reconstruction& source, const Sim3d& ref_from_source,
                    const std::vector<CommonPoint>& inliers, Reconstruction* reference) {
  FuseStats stats;
  stats.num_new_images = AddNewImages(source, ref_from_source, reference);
  std::map<point3D_t, point3D_t> target_of;
  for (const CommonPoint& c : inliers) target_of[c.source_point3D_id] = c.reference_point3D_id;

  for (point3D_t sid : SortedPointIds(source)) {
    const Point3D& s = source.points3D.at(sid);
    point3D_t target = kInvalidPoint3DId;
    auto tit = target_of.find(sid);
    if (tit != target_of.end() && reference->points3D.count(tit->second)) target = tit->second;
    std::vector<TrackElement> free;
    for (const TrackElement& el : s.track) {
      auto iit = reference->images.find(el.image_id);
      if (iit == reference->images.end() || !iit->second.registered) continue;
      const Point2D& p2 = iit->second.points2D.at(el.point2D_idx);
      if (!p2.HasPoint3D()) {
        free.push_back(el);
      } else if (target == kInvalidPoint3DId) {
        target = p2.point3D_id;  // shared keypoint of an image in both models
      }
    }
    if (target != kInvalidPoint3DId) {
      size_t added = 0;
      for (const TrackElement& el : free) {
        if (TrackHasImage(reference->points3D.at(target), el.image_id)) continue;
        AddObservation(reference, target, el);
        ++added;
      }
      stats.num_new_observations += added;
      ++stats.num_merged_points;
    } else if (free.size() >= 2) {
      AddPoint3D(reference, ref_from_source * s.xyz, free);
      stats.num_new_observations += free.size();
      ++stats.num_new_points;
    }
  }
  return stats;
}

size_t FilterObservations(double max_error_px, Reconstruction* rec) {
  std::vector<TrackElement> bad;
  for (point3D_t id : SortedPointIds(*rec)) {
    const Point3D& point = rec->points3D.at(id);
    for (const TrackElement& el : point.track)
      if (!(ReprojectionError(*rec, point, el) <= max_error_px)) bad.push_back(el);
  }
  for (const TrackElement& el : bad) DeleteObservation(rec, el.image_id, el.point2D_idx);
  return bad.size();
}

}  // namespace psfm
