#include "synth/model_compare.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include <nlohmann/json.hpp>

#include "core/check.h"
#include "geometry/similarity.h"

namespace psfm {
namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  const size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + mid, v.end());
  const double hi = v[mid];
  if (v.size() % 2 == 1) return hi;
  return 0.5 * (hi + *std::max_element(v.begin(), v.begin() + mid));
}

double Rmse(const std::vector<double>& v) {
  if (v.empty()) return 0;
  double s = 0;
  for (double x : v) s += x * x;
  return std::sqrt(s / v.size());
}

// Angle of the rotation a * b^-1, degrees.
double RotationErrorDeg(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return Eigen::AngleAxisd((a * b.inverse()).normalized()).angle() * kRadToDeg;
}

}  // namespace

void ModelCompareOptions::Check() const {
  if (!(max_alignment_error_gsd > 0)) throw InputError("ModelCompareOptions.max_alignment_error_gsd must be > 0");
  if (min_common_images < 3) throw InputError("ModelCompareOptions.min_common_images must be >= 3");
}

ModelComparison CompareToGroundTruth(const Reconstruction& estimate, const Reconstruction& ground_truth, double gsd_m,
                                     const ModelCompareOptions& options) {
  options.Check();
  if (!(gsd_m > 0)) throw InputError("CompareToGroundTruth: gsd_m must be > 0");
  ModelComparison r;
  r.gsd_m = gsd_m;
  r.num_ground_truth_images = ground_truth.images.size();
  std::unordered_map<std::string, const Image*> gt_by_name;
  for (const auto& kv : ground_truth.images) gt_by_name[kv.second.name] = &kv.second;
  std::vector<const Image*> est_images, gt_images;
  std::vector<Eigen::Vector3d> est_centers, gt_centers;
  for (const auto& kv : estimate.images) {
    if (!kv.second.registered) continue;
    const auto it = gt_by_name.find(kv.second.name);
    if (it == gt_by_name.end()) continue;
    est_images.push_back(&kv.second);
    gt_images.push_back(it->second);
    est_centers.push_back(ProjectionCenter(kv.second.cam_from_world));
    gt_centers.push_back(ProjectionCenter(it->second->cam_from_world));
  }
  r.num_registered = est_images.size();
  r.registered_ratio = r.num_ground_truth_images == 0 ? 0.0 : static_cast<double>(r.num_registered) / r.num_ground_truth_images;
  r.num_points3D = estimate.points3D.size();
  r.num_observations = NumObservations(estimate);
  r.mean_track_length = MeanTrackLength(estimate);
  double sum = 0;
  size_t n = 0;
  for (const auto& kv : estimate.points3D)
    for (const auto& el : kv.second.track) {
      const double e = ReprojectionError(estimate, kv.second, el);
      if (std::isfinite(e)) {
        sum += e;
        ++n;
      }
    }
  r.mean_reprojection_error_px = n == 0 ? 0.0 : sum / n;
  if (r.num_registered < static_cast<size_t>(options.min_common_images)) return r;

  RansacOptions ransac = options.ransac;
  ransac.max_error = options.max_alignment_error_gsd * gsd_m;
  const RansacReport<Sim3d> fit = EstimateSim3dRansac(est_centers, gt_centers, ransac);
  if (!fit.success) return r;
  r.success = true;
  r.gt_from_estimate = fit.model;
  r.num_alignment_inliers = fit.num_inliers;
  std::vector<double> center_err, rot_err;
  for (size_t i = 0; i < est_images.size(); ++i) {
    const Rigid3d aligned = TransformPose(fit.model, est_images[i]->cam_from_world);
    center_err.push_back((ProjectionCenter(aligned) - gt_centers[i]).norm());
    rot_err.push_back(RotationErrorDeg(aligned.rotation, gt_images[i]->cam_from_world.rotation));
  }
  r.center_error_median_m = Median(center_err);
  r.center_error_rmse_m = Rmse(center_err);
  r.center_error_max_m = *std::max_element(center_err.begin(), center_err.end());
  r.center_error_median_gsd = r.center_error_median_m / gsd_m;
  r.center_error_rmse_gsd = r.center_error_rmse_m / gsd_m;
  r.rotation_error_median_deg = Median(rot_err);
  r.rotation_error_max_deg = *std::max_element(rot_err.begin(), rot_err.end());
  return r;
}

std::string ModelComparisonToJson(const ModelComparison& c) {
  nlohmann::json j;
  j["success"] = c.success;
  j["num_ground_truth_images"] = c.num_ground_truth_images;
  j["num_registered"] = c.num_registered;
  j["registered_ratio"] = c.registered_ratio;
  j["num_alignment_inliers"] = c.num_alignment_inliers;
  j["center_error_median_m"] = c.center_error_median_m;
  j["center_error_rmse_m"] = c.center_error_rmse_m;
  j["center_error_max_m"] = c.center_error_max_m;
  j["center_error_median_gsd"] = c.center_error_median_gsd;
  j["center_error_rmse_gsd"] = c.center_error_rmse_gsd;
  j["rotation_error_median_deg"] = c.rotation_error_median_deg;
  j["rotation_error_max_deg"] = c.rotation_error_max_deg;
  j["mean_reprojection_error_px"] = c.mean_reprojection_error_px;
  j["num_points3D"] = c.num_points3D;
  j["num_observations"] = c.num_observations;
  j["mean_track_length"] = c.mean_track_length;
  j["gsd_m"] = c.gsd_m;
  const Sim3d& s = c.gt_from_estimate;
  j["gt_from_estimate"] = {{"scale", s.scale},
                           {"qw", s.rotation.w()}, {"qx", s.rotation.x()}, {"qy", s.rotation.y()}, {"qz", s.rotation.z()},
                           {"tx", s.translation.x()}, {"ty", s.translation.y()}, {"tz", s.translation.z()}};
  return j.dump(2);
}

}  // namespace psfm
