#include "mapper/self_calibration.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/check.h"

namespace psfm {

void SelfCalibrationOptions::Check() const {
  auto fail = [](const char* field, const char* rule) {
    throw InputError(std::string("SelfCalibrationOptions.") + field + " must be " + rule);
  };
  if (min_num_images < 2) fail("min_num_images", ">= 2");
  if (min_num_observations < 0) fail("min_num_observations", ">= 0");
  if (!(max_focal_ratio > 1)) fail("max_focal_ratio", "> 1");
  if (!(max_abs_k1 >= 0)) fail("max_abs_k1", ">= 0");
  if (!(max_abs_k2 >= 0)) fail("max_abs_k2", ">= 0");
  if (!(max_principal_point_shift >= 0)) fail("max_principal_point_shift", ">= 0");
  if (principal_point_min_num_images < 2) fail("principal_point_min_num_images", ">= 2");
  if (!(principal_point_retry_growth >= 1)) fail("principal_point_retry_growth", ">= 1");
  if (!(principal_point_min_gain >= 0 && principal_point_min_gain < 1)) fail("principal_point_min_gain", "in [0, 1)");
}

namespace {

// Largest squared normalized radius of the image corners under `camera` (pinhole part).
double MaxCornerRadius2(const Camera& camera) {
  double r2 = 0;
  for (double u : {0.0, camera.width - 1.0})
    for (double v : {0.0, camera.height - 1.0}) {
      const double x = (u - camera.cx()) / camera.fx(), y = (v - camera.cy()) / camera.fy();
      r2 = std::max(r2, x * x + y * y);
    }
  return r2;
}

}  // namespace

std::string CheckIntrinsicsBounds(const Camera& camera, const Camera& prior, const SelfCalibrationOptions& o) {
  std::ostringstream why;
  const double ratio = camera.fx() / prior.fx();
  for (int k = 0; k < kNumBrownParams; ++k)
    if (!std::isfinite(camera.params[k])) return "non-finite intrinsics";
  if (!(ratio <= o.max_focal_ratio && ratio >= 1 / o.max_focal_ratio)) {
    why << "focal " << camera.fx() << " px is " << ratio << " x the prior " << prior.fx() << " px (bound "
        << o.max_focal_ratio << ")";
    return why.str();
  }
  const double k1 = camera.params[kK1], k2 = camera.params[kK2];
  if (std::abs(k1) > o.max_abs_k1) {
    why << "|k1| = " << std::abs(k1) << " > " << o.max_abs_k1;
    return why.str();
  }
  if (std::abs(k2) > o.max_abs_k2) {
    why << "|k2| = " << std::abs(k2) << " > " << o.max_abs_k2;
    return why.str();
  }
  // d/dr [r (1 + k1 r^2 + k2 r^4)] = 1 + 3 k1 t + 5 k2 t^2 with t = r^2, over t in [0, t_max]
  // (10% beyond the corners): its minimum is at an end or at the vertex of the parabola.
  const double t_max = 1.21 * MaxCornerRadius2(camera);
  auto slope = [&](double t) { return 1 + 3 * k1 * t + 5 * k2 * t * t; };
  double min_slope = std::min(slope(0), slope(t_max));
  if (k2 > 0) {
    const double t_vertex = -3 * k1 / (10 * k2);
    if (t_vertex > 0 && t_vertex < t_max) min_slope = std::min(min_slope, slope(t_vertex));
  }
  if (!(min_slope > 0.05)) {
    why << "distortion k1 = " << k1 << ", k2 = " << k2 << " folds back inside the image";
    return why.str();
  }
  const double shift = std::hypot(camera.cx() - prior.cx(), camera.cy() - prior.cy());
  if (shift > o.max_principal_point_shift * std::max(prior.width, prior.height)) {
    why << "principal point moved " << shift << " px from the prior";
    return why.str();
  }
  return "";
}

std::map<camera_t, size_t> CountCameraObservations(const Reconstruction& rec) {
  std::map<camera_t, size_t> counts;
  for (const auto& [id, image] : rec.images) {
    if (!image.registered) continue;
    size_t n = 0;
    for (const Point2D& p : image.points2D) n += p.HasPoint3D();
    counts[image.camera_id] += n;
  }
  return counts;
}

namespace {

// The calibrating BA of SelfCalibratingBundleAdjust with the principal point refined or not:
// cameras that leave their bounds are frozen (reset to the prior, fixed) and the BA is solved
// again without them.
BundleAdjustmentSummary SolveWithBounds(const BundleAdjustmentOptions& ba, const SelfCalibrationOptions& options,
                                        bool refine_principal_point, const std::map<camera_t, Camera>& priors,
                                        const BundleAdjustmentConfig& images, std::set<camera_t>* frozen,
                                        Reconstruction* rec, bool* any_variable) {
  BundleAdjustmentConfig config = images;
  const std::map<camera_t, size_t> observations = CountCameraObservations(*rec);
  BundleAdjustmentSummary summary;
  // At most one extra solve per camera: each pass either keeps every camera or freezes one more.
  for (size_t pass = 0; pass <= rec->cameras.size(); ++pass) {
    config.constant_cameras.clear();
    *any_variable = false;
    for (const auto& [id, camera] : rec->cameras) {
      auto obs = observations.find(id);
      const bool eligible = options.enabled &&
                            static_cast<int>(config.variable_images.size()) >= options.min_num_images &&
                            obs != observations.end() &&
                            static_cast<int>(obs->second) >= options.min_num_observations &&
                            !options.fixed_camera_ids.count(id) && !frozen->count(id) && priors.count(id);
      if (eligible)
        *any_variable = true;
      else
        config.constant_cameras.insert(id);
    }
    BundleAdjustmentOptions ba_options = ba;
    ba_options.refine_intrinsics = *any_variable;
    ba_options.refine_principal_point = refine_principal_point;
    // Snapshot of poses and points, so a camera that leaves its bounds is undone whole.
    const Reconstruction snapshot = *any_variable ? *rec : Reconstruction();
    summary = MakeBundleAdjuster(ba_options)->Solve(config, rec);
    if (!*any_variable) break;
    bool reset = false;
    for (const auto& [id, camera] : rec->cameras) {
      if (config.constant_cameras.count(id)) continue;
      if (!CheckIntrinsicsBounds(camera, priors.at(id), options).empty()) {
        frozen->insert(id);
        reset = true;
      }
    }
    if (!reset) break;
    // Undo the BA, reset the frozen cameras to their priors and solve again without them.
    *rec = snapshot;
    for (camera_t id : *frozen)
      if (rec->cameras.count(id) && priors.count(id)) rec->cameras.at(id) = priors.at(id);
  }
  return summary;
}

}  // namespace

BundleAdjustmentSummary SelfCalibratingBundleAdjust(const BundleAdjustmentOptions& ba,
                                                    const SelfCalibrationOptions& options,
                                                    const std::map<camera_t, Camera>& priors,
                                                    std::set<camera_t>* frozen, Reconstruction* rec,
                                                    std::set<camera_t>* changed, PrincipalPointState* principal_point) {
  PSFM_CHECK(frozen != nullptr && rec != nullptr);
  const std::map<camera_t, Camera> before = rec->cameras;
  BundleAdjustmentConfig config;
  for (image_t id : RegisteredImageIds(*rec)) config.variable_images.insert(id);
  const bool auto_pp = principal_point != nullptr && options.enabled && options.auto_principal_point &&
                       !options.refine_principal_point;
  const bool refine_pp = options.refine_principal_point || (auto_pp && principal_point->refined);
  bool any_variable = false;
  BundleAdjustmentSummary summary =
      SolveWithBounds(ba, options, refine_pp, priors, config, frozen, rec, &any_variable);
  const size_t num_images = config.variable_images.size();
  if (auto_pp && !principal_point->refined && any_variable && summary.success &&
      static_cast<int>(num_images) >= options.principal_point_min_num_images &&
      (principal_point->last_trial_images == 0 ||
       num_images >= options.principal_point_retry_growth * principal_point->last_trial_images)) {
    // The trial: the converged BA again with cx, cy variable; kept only if it pays.
    PrincipalPointTrial& trial = principal_point->last_trial;
    trial = PrincipalPointTrial();
    trial.tried = true;
    trial.num_images = num_images;
    principal_point->last_trial_images = num_images;
    const Reconstruction snapshot = *rec;
    std::set<camera_t> trial_frozen = *frozen;
    const BundleAdjustmentSummary s =
        SolveWithBounds(ba, options, true, priors, config, &trial_frozen, rec, &any_variable);
    trial.rmse_before_px = summary.final_rmse_px;
    trial.rmse_after_px = s.final_rmse_px;
    trial.num_iterations = s.num_iterations;
    const double gain = summary.final_rmse_px > 0 ? 1 - s.final_rmse_px / summary.final_rmse_px : 0;
    std::ostringstream why;
    why << num_images << " images, reprojection RMSE " << summary.final_rmse_px << " -> " << s.final_rmse_px
        << " px";
    if (!s.success) {
      why << ": not kept, the BA failed (" << s.message << ")";
    } else if (trial_frozen.size() != frozen->size()) {
      why << ": not kept, a camera left its bounds";
    } else if (!(gain >= options.principal_point_min_gain)) {
      why << ": not kept, a gain of " << 100 * gain << "% (< " << 100 * options.principal_point_min_gain << "%)";
    } else {
      trial.kept = true;
      principal_point->refined = true;
      why << ": kept, refined from now on";
    }
    trial.reason = why.str();
    if (trial.kept) {
      summary.num_iterations += s.num_iterations;
      summary.final_rmse_px = s.final_rmse_px;
      summary.time_s += s.time_s;
    } else {
      *rec = snapshot;
    }
  }
  if (changed != nullptr)
    for (const auto& [id, camera] : rec->cameras) {
      auto it = before.find(id);
      if (it == before.end() || it->second.params != camera.params) changed->insert(id);
    }
  return summary;
}

std::map<camera_t, CameraCalibration> DescribeCalibration(const Reconstruction& rec,
                                                          const std::map<camera_t, Camera>& priors,
                                                          const std::set<camera_t>& frozen) {
  std::map<camera_t, CameraCalibration> out;
  const std::map<camera_t, size_t> observations = CountCameraObservations(rec);
  for (const auto& [id, camera] : rec.cameras) {
    CameraCalibration& c = out[id];
    c.current = camera;
    c.prior = priors.count(id) ? priors.at(id) : camera;
    c.num_observations = observations.count(id) ? observations.at(id) : 0;
    c.frozen = frozen.count(id) > 0;
    c.refined = !c.frozen && c.current.params != c.prior.params;
    if (c.frozen) c.reason = "left its bounds: reset to the prior and fixed";
  }
  return out;
}

}  // namespace psfm
