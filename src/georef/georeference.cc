#include "georef/georeference.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <set>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include <Eigen/Eigenvalues>

#include "core/check.h"
#include "geometry/similarity.h"

namespace psfm {
namespace {

std::string Basename(const std::string& path) {
  const size_t slash = path.find_last_of("/\\");
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

// Finds model images by full name, else by a unique basename (OpenDroneMap lists basenames).
class ImageNameIndex {
 public:
  explicit ImageNameIndex(const Reconstruction& rec) {
    for (const auto& [id, image] : rec.images) {
      by_name_[image.name] = id;
      by_basename_[Basename(image.name)].push_back(id);
    }
  }
  // kInvalidImageId if unknown; InputError if the basename is ambiguous.
  image_t Find(const std::string& name, const std::string& where) const {
    auto it = by_name_.find(name);
    if (it != by_name_.end()) return it->second;
    auto bit = by_basename_.find(Basename(name));
    if (bit == by_basename_.end()) return kInvalidImageId;
    if (bit->second.size() > 1) throw InputError(where + ": image name '" + name + "' matches several model images");
    return bit->second.front();
  }

 private:
  std::map<std::string, image_t> by_name_;
  std::map<std::string, std::vector<image_t>> by_basename_;
};

// A GCP resolved against the model: registered-image observations, surveyed local position.
struct ResolvedGcp {
  std::string name;
  bool control = false;
  Eigen::Vector3d surveyed_local = Eigen::Vector3d::Zero();
  std::vector<ControlPointObservation> observations;
};

// Surveyed coordinates in a metric CRS: the file's, or for a geographic file (lon, lat, h)
// the UTM zone of the mean position.
std::vector<Eigen::Vector3d> SurveyedInMetricCrs(const GcpList& gcps, std::string* metric_crs) {
  CrsTransformer file_crs(gcps.crs);  // InputError for an unknown CRS
  std::vector<Eigen::Vector3d> xyz;
  for (const auto& p : gcps.points) xyz.push_back(p.xyz);
  *metric_crs = file_crs.definition();
  if (!file_crs.IsGeographic()) return xyz;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : xyz) mean += p / static_cast<double>(xyz.size());
  CrsTransformer utm(UtmCrsForLonLat(mean.x(), mean.y()));
  *metric_crs = utm.definition();
  for (auto& p : xyz) p = utm.FromWgs84(Eigen::Vector3d(p.y(), p.x(), p.z()));
  return xyz;
}

// A check point seen in fewer than 2 registered images is kept (listed, not triangulated) with
// a warning; a control point needs 2 views and is an InputError otherwise.
std::vector<ResolvedGcp> ResolveGcps(const Reconstruction& rec, const GcpList& gcps,
                                     const std::vector<std::string>& control_names, double gcp_image_long_side_px,
                                     LocalFrame* frame, std::vector<std::string>* warnings) {
  std::set<std::string> control(control_names.begin(), control_names.end());
  for (const auto& name : control_names) {
    if (gcps.Find(name) < 0) {
      throw InputError("control point '" + name + "' is not in the GCP file '" + gcps.source + "'");
    }
  }
  if (control.size() < kMinControlPoints) {
    throw InputError(std::to_string(control.size()) + " control point(s) given; at least " +
                     std::to_string(kMinControlPoints) + " are needed for geo-referencing");
  }
  const std::vector<Eigen::Vector3d> crs_xyz = SurveyedInMetricCrs(gcps, &frame->crs);
  frame->offset = RoundedMeanOffset(crs_xyz);
  const ImageNameIndex index(rec);
  std::vector<ResolvedGcp> out;
  for (size_t i = 0; i < gcps.points.size(); ++i) {
    const GroundControlPoint& p = gcps.points[i];
    ResolvedGcp r{p.name, control.count(p.name) > 0, frame->ToLocal(crs_xyz[i]), {}};
    std::set<image_t> seen;
    for (const auto& obs : p.observations) {
      const std::string where = gcps.source + ":" + std::to_string(obs.line) + ": GCP '" + p.name + "'";
      const image_t id = index.Find(obs.image_name, where);
      if (id == kInvalidImageId) {
        // GCP files often cover a larger flight than the images given; the observation is ignored.
        warnings->push_back(where + ": image '" + obs.image_name + "' is not in the model; observation ignored");
        continue;
      }
      if (!rec.images.at(id).registered || !seen.insert(id).second) continue;
      const Camera& camera = rec.cameras.at(rec.images.at(id).camera_id);
      const double long_side = std::max(camera.width, camera.height);
      const Eigen::Vector2d xy =
          gcp_image_long_side_px > 0 ? Eigen::Vector2d(obs.xy * (long_side / gcp_image_long_side_px)) : obs.xy;
      if (xy.x() < 0 || xy.y() < 0 || xy.x() > camera.width || xy.y() > camera.height) {
        std::ostringstream s;
        s << where << ": pixel (" << xy.x() << ", " << xy.y() << ") is outside the " << camera.width << "x"
          << camera.height << " image '" << obs.image_name << "' (see --gcp-image-size)";
        warnings->push_back(s.str());
      }
      r.observations.push_back({id, xy});
    }
    if (r.observations.size() < 2) {
      const std::string what = "'" + p.name + "' is seen in " + std::to_string(r.observations.size()) +
                               " registered image(s) of the model; at least 2 are needed to triangulate it";
      if (r.control) throw InputError("control point " + what);
      warnings->push_back("check point " + what + " (left out of the statistics)");
    }
    out.push_back(std::move(r));
  }
  return out;
}

std::optional<Eigen::Vector3d> TriangulateGcp(const Reconstruction& rec,
                                              const std::vector<ControlPointObservation>& observations,
                                              const TriangulationOptions& options) {
  std::vector<Rigid3d> cams;
  std::vector<Eigen::Vector2d> normalized;
  for (const auto& obs : observations) {
    const Image& image = rec.images.at(obs.image_id);
    cams.push_back(image.cam_from_world);
    normalized.push_back(ImageToNormalized(rec.cameras.at(image.camera_id), obs.xy));
  }
  return TriangulatePoint(cams, normalized, options);
}

// The geometry of one GCP triangulated at x (GeoreferenceOptions::gcp_max_error_px).
struct GcpGeometry {
  double max_error_px = 0;  // largest reprojection error of the observations
  size_t worst = 0;         // the observation with that error
  double max_angle_deg = 0;
  double sigma_per_px = std::numeric_limits<double>::infinity();  // model units per pixel
};

GcpGeometry MeasureGcp(const Reconstruction& rec, const std::vector<ControlPointObservation>& observations,
                       const Eigen::Vector3d& x) {
  GcpGeometry g;
  Eigen::Matrix3d information = Eigen::Matrix3d::Zero();
  std::vector<Eigen::Vector3d> centers;
  for (size_t i = 0; i < observations.size(); ++i) {
    const Image& image = rec.images.at(observations[i].image_id);
    const Camera& camera = rec.cameras.at(image.camera_id);
    const Eigen::Vector3d p = image.cam_from_world * x;
    Eigen::Vector2d pixel;
    const double error = ProjectToImage(camera, p, &pixel) ? (pixel - observations[i].xy).norm()
                                                           : std::numeric_limits<double>::infinity();
    if (i == 0 || error > g.max_error_px) g.max_error_px = error, g.worst = i;
    if (p.z() > 0) {
      // Pinhole Jacobian of the pixel with respect to the point (distortion left out: this is
      // an uncertainty, not a residual).
      Eigen::Matrix<double, 2, 3> d;
      d << 1, 0, -p.x() / p.z(), 0, 1, -p.y() / p.z();
      const Eigen::Matrix<double, 2, 3> j =
          (camera.MeanFocal() / p.z()) * d * image.cam_from_world.rotation.toRotationMatrix();
      information += j.transpose() * j;
    }
    centers.push_back(ProjectionCenter(image.cam_from_world));
  }
  for (size_t a = 0; a < centers.size(); ++a)
    for (size_t b = a + 1; b < centers.size(); ++b)
      g.max_angle_deg = std::max(g.max_angle_deg, TriangulationAngleDeg(centers[a], centers[b], x));
  const double smallest = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(information).eigenvalues()(0);
  if (smallest > 0) g.sigma_per_px = 1.0 / std::sqrt(smallest);
  return g;
}

// The pixel threshold of gcp_max_error_px for this model's GCP coordinates.
double GcpErrorThresholdPx(const Reconstruction& rec, const ResolvedGcp& g, const GeoreferenceOptions& options) {
  double scale = 1;
  if (options.gcp_image_long_side_px > 0 && !g.observations.empty()) {
    const Camera& camera = rec.cameras.at(rec.images.at(g.observations.front().image_id).camera_id);
    scale = std::max(1.0, std::max(camera.width, camera.height) / options.gcp_image_long_side_px);
  }
  return options.gcp_max_error_px * scale;
}

// The triangulation checks of every GCP in the unreferenced model (see gcp_max_error_px): drops
// observations that disagree with the others (warned, listed in the report) and returns the
// flagged GCPs, name -> reason.
std::map<std::string, std::string> CheckGcpTriangulations(const Reconstruction& rec, const GeoreferenceOptions& options,
                                                          std::vector<ResolvedGcp>* gcps, GeoreferenceReport* report) {
  std::map<std::string, std::string> flags;
  const double gsd = EstimateGsd(rec);
  for (ResolvedGcp& g : *gcps) {
    if (g.observations.size() < 2) continue;
    const double threshold = GcpErrorThresholdPx(rec, g, options);
    auto x = TriangulateGcp(rec, g.observations, options.triangulation);
    GcpGeometry geometry = x ? MeasureGcp(rec, g.observations, *x) : GcpGeometry{};
    // Leave-one-out: drop the observation without which the others agree best.
    while (x && geometry.max_error_px > threshold && g.observations.size() >= 3) {
      size_t best = 0;
      std::optional<Eigen::Vector3d> best_x;
      GcpGeometry best_geometry;
      best_geometry.max_error_px = std::numeric_limits<double>::infinity();
      for (size_t k = 0; k < g.observations.size(); ++k) {
        std::vector<ControlPointObservation> rest = g.observations;
        rest.erase(rest.begin() + static_cast<std::ptrdiff_t>(k));
        auto y = TriangulateGcp(rec, rest, options.triangulation);
        if (!y) continue;
        const GcpGeometry gy = MeasureGcp(rec, rest, *y);
        if (gy.max_error_px < best_geometry.max_error_px) best = k, best_x = y, best_geometry = gy;
      }
      if (!best_x) break;
      const ControlPointObservation dropped = g.observations[best];
      std::vector<ControlPointObservation> rest = g.observations;
      rest.erase(rest.begin() + static_cast<std::ptrdiff_t>(best));
      Eigen::Vector2d pixel;
      const Image& image = rec.images.at(dropped.image_id);
      const double off = ProjectToImage(rec.cameras.at(image.camera_id), image.cam_from_world * *best_x, &pixel)
                             ? (pixel - dropped.xy).norm()
                             : std::numeric_limits<double>::infinity();
      char buf[160];
      std::snprintf(buf, sizeof(buf), "%.1f px", off);
      report->warnings.push_back("GCP '" + g.name + "': its observation in '" + image.name + "' is " + buf +
                                 " from where the other " + std::to_string(rest.size()) +
                                 " observations put the point; dropped");
      report->dropped_observations.push_back(g.name + ": " + image.name);
      g.observations = std::move(rest);
      x = best_x;
      geometry = best_geometry;
    }
    if (!x) continue;  // reported where the triangulation is needed
    char buf[256];
    if (geometry.max_error_px > threshold) {
      std::snprintf(buf, sizeof(buf), "its %zu observations disagree: one reprojects %.1f px off (threshold %.1f px)",
                    g.observations.size(), geometry.max_error_px, threshold);
      flags[g.name] = buf;
    } else if (gsd > 0 && geometry.sigma_per_px > options.gcp_weak_sigma_gsd * gsd) {
      std::snprintf(buf, sizeof(buf),
                    "weak ray geometry: %zu rays, largest angle %.1f deg; the point moves %.1f GSD per pixel of "
                    "image error (threshold %.1f)",
                    g.observations.size(), geometry.max_angle_deg, geometry.sigma_per_px / gsd,
                    options.gcp_weak_sigma_gsd);
      flags[g.name] = buf;
    }
  }
  return flags;
}

// Triangulates every GCP in `rec` (local frame) and fills the control/check residual lists;
// the GCPs named in `flags` are marked flagged with the reason.
void CompareGcps(const Reconstruction& rec, const std::vector<ResolvedGcp>& gcps, const GeoreferenceOptions& options,
                 const std::map<std::string, std::string>& flags, GeoreferenceReport* report) {
  report->control_points.clear();
  report->check_points.clear();
  const double gsd = EstimateGsd(rec);
  for (const auto& g : gcps) {
    PointResidual r;
    r.name = g.name;
    r.control = g.control;
    r.num_observations = g.observations.size();
    r.surveyed = g.surveyed_local;
    if (auto it = flags.find(g.name); it != flags.end()) r.flagged = true, r.flag_reason = it->second;
    if (g.observations.size() < 2) {
      // Warned about in ResolveGcps.
    } else if (auto x = TriangulateGcp(rec, g.observations, options.triangulation)) {
      r.valid = true;
      r.estimated = *x;
      r.residual_m = *x - g.surveyed_local;
      const GcpGeometry geometry = MeasureGcp(rec, g.observations, *x);
      r.max_reprojection_px = geometry.max_error_px;
      r.max_ray_angle_deg = geometry.max_angle_deg;
      r.sigma_per_px_gsd = gsd > 0 && std::isfinite(geometry.sigma_per_px) ? geometry.sigma_per_px / gsd : 0;
    } else {
      report->warnings.push_back("GCP '" + g.name + "' could not be triangulated in the geo-referenced model");
    }
    (g.control ? report->control_points : report->check_points).push_back(r);
  }
  report->control_stats = ComputeResidualStatistics(report->control_points);
  report->check_stats = ComputeResidualStatistics(report->check_points);
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  const size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + mid, v.end());
  return v[mid];
}

std::string FormatStats(const char* what, const ResidualStatistics& s) {
  char buf[256];
  std::snprintf(buf, sizeof(buf), "%zu %s, mean |X| %.3f |Y| %.3f |Z| %.3f m", s.count, what, s.mean_abs_m.x(),
                s.mean_abs_m.y(), s.mean_abs_m.z());
  return buf;
}

}  // namespace

void GeoreferenceOptions::Check() const {
  if (!(gcp_sigma_m > 0)) throw InputError("GeoreferenceOptions.gcp_sigma_m must be > 0 (metres)");
  if (!(gps_sigma_m > 0)) throw InputError("GeoreferenceOptions.gps_sigma_m must be > 0 (metres)");
  if (!(gsd_m >= 0)) throw InputError("GeoreferenceOptions.gsd_m must be >= 0 (metres; 0 = estimate)");
  if (!(gcp_image_long_side_px >= 0))
    throw InputError("GeoreferenceOptions.gcp_image_long_side_px must be >= 0 (pixels; 0 = full resolution)");
  // Nested fields are named by their struct (tools/field_flags.h maps them to flags).
  if (!(gps_ransac.max_error > 0)) throw InputError("RansacOptions.max_error must be > 0 (GPS inliers, metres)");
  if (!(gps_max_inlier_m >= gps_ransac.max_error))
    throw InputError("GeoreferenceOptions.gps_max_inlier_m must be >= the GPS inlier distance (metres)");
  if (!(triangulation.min_angle_deg >= 0))
    throw InputError("TriangulationOptions.min_angle_deg must be >= 0 (GCP triangulation)");
  if (!(outlier_ratio > 1)) throw InputError("GeoreferenceOptions.outlier_ratio must be > 1 (x the median residual)");
  if (!(outlier_min_gsd >= 0)) throw InputError("GeoreferenceOptions.outlier_min_gsd must be >= 0 (GSD)");
  ba.Check();
}

ResidualStatistics ComputeResidualStatistics(const std::vector<PointResidual>& residuals) {
  ResidualStatistics s;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero(), sum_sq = Eigen::Vector3d::Zero();
  double sum_norm_sq = 0;
  for (const auto& r : residuals) {
    if (!r.valid || r.flagged) continue;
    const Eigen::Vector3d a = r.residual_m.cwiseAbs();
    ++s.count;
    s.max_abs_m = s.max_abs_m.cwiseMax(a);
    sum += a;
    sum_sq += a.cwiseProduct(a);
    sum_norm_sq += r.residual_m.squaredNorm();
  }
  if (s.count == 0) return s;
  const double n = static_cast<double>(s.count);
  s.mean_abs_m = sum / n;
  if (s.count > 1) {
    const Eigen::Vector3d var = (sum_sq - n * s.mean_abs_m.cwiseProduct(s.mean_abs_m)) / (n - 1);
    s.std_abs_m = var.cwiseMax(0.0).cwiseSqrt();
  }
  s.rmse_3d_m = std::sqrt(sum_norm_sq / n);
  return s;
}

double EstimateGsd(const Reconstruction& rec) {
  std::vector<double> per_image;
  for (const auto& [id, image] : rec.images) {
    if (!image.registered) continue;
    std::vector<double> depths;
    for (const auto& p2 : image.points2D) {
      if (!p2.HasPoint3D()) continue;
      auto it = rec.points3D.find(p2.point3D_id);
      if (it == rec.points3D.end()) continue;
      const double z = (image.cam_from_world * it->second.xyz).z();
      if (z > 0) depths.push_back(z);
    }
    if (!depths.empty()) per_image.push_back(Median(depths) / rec.cameras.at(image.camera_id).MeanFocal());
  }
  return Median(per_image);
}

namespace {

// Similarity on the GCPs of `resolved` marked control, absolute BA, comparison of all GCPs.
// report->frame must be set; false with report->message when the geometry is degenerate.
bool AdjustToControlPoints(const Reconstruction& rec, const std::vector<ResolvedGcp>& resolved,
                           const GeoreferenceOptions& options, const std::map<std::string, std::string>& flags,
                           GeoreferenceResult* result) {
  GeoreferenceReport& report = result->report;
  // Similarity on the control points triangulated in the unreferenced model (Eq. 7).
  std::vector<Eigen::Vector3d> model_xyz, local_xyz;
  std::vector<ControlPointConstraint> constraints;
  for (const auto& g : resolved) {
    if (!g.control) continue;
    auto x = TriangulateGcp(rec, g.observations, options.triangulation);
    if (!x) {
      throw InputError("control point '" + g.name + "' cannot be triangulated from its " +
                       std::to_string(g.observations.size()) +
                       " observations (rays nearly parallel or inconsistent image measurements)");
    }
    model_xyz.push_back(*x);
    local_xyz.push_back(g.surveyed_local);
    ControlPointConstraint c;
    c.observations = g.observations;
    c.prior_xyz = g.surveyed_local;
    c.prior_sigma_m = Eigen::Vector3d::Constant(options.gcp_sigma_m);
    constraints.push_back(c);
  }
  const std::optional<Sim3d> sim = EstimateSim3d(model_xyz, local_xyz);
  result->model = rec;
  if (!sim) {
    report.message = "the control points are degenerate (collinear or coincident); no similarity";
    return false;
  }
  report.local_from_model = *sim;
  TransformReconstruction(*sim, &result->model);
  for (size_t i = 0; i < constraints.size(); ++i) constraints[i].xyz = *sim * model_xyz[i];
  if (options.run_ba) {
    report.ba_run = true;
    report.ba = AbsoluteBundleAdjust(options.ba, &constraints, {}, &result->model);
    if (!report.ba.success) {
      report.message = "absolute bundle adjustment failed: " + report.ba.message;
      return false;
    }
  }
  CompareGcps(result->model, resolved, options, flags, &report);
  report.gsd_m = options.gsd_m > 0 ? options.gsd_m : EstimateGsd(result->model);
  return true;
}

// Control points far off the others, found before the BA (the BA would absorb a wrong point
// into the model: measured on a 50 m error, its residual after the BA is 0.04 m while check
// points move by 23 m). Least-median similarity over every triple of control points, refit on
// the points within outlier_ratio x its median residual (or outlier_min_gsd GSD); a point is
// flagged when its residual is > outlier_ratio x the median and > outlier_min_gsd GSD.
// Needs 4 control points (3 always fit up to the similarity's redundancy). Returns name ->
// residual (metres); *gsd_m is the GSD used (metres).
std::map<std::string, double> FindControlOutliers(const Reconstruction& rec, const std::vector<ResolvedGcp>& resolved,
                                                  const GeoreferenceOptions& options, double* gsd_m) {
  std::vector<std::string> names;
  std::vector<Eigen::Vector3d> model_xyz, local_xyz;
  for (const auto& g : resolved) {
    if (!g.control) continue;
    if (auto x = TriangulateGcp(rec, g.observations, options.triangulation)) {
      names.push_back(g.name);
      model_xyz.push_back(*x);
      local_xyz.push_back(g.surveyed_local);
    }
  }
  const size_t n = names.size();
  if (n < 4) return {};
  auto residuals_of = [&](const Sim3d& sim) {
    std::vector<double> r(n);
    for (size_t i = 0; i < n; ++i) r[i] = (sim * model_xyz[i] - local_xyz[i]).norm();
    return r;
  };
  std::optional<Sim3d> best;
  double best_median = std::numeric_limits<double>::infinity();
  for (size_t a = 0; a < n; ++a)
    for (size_t b = a + 1; b < n; ++b)
      for (size_t c = b + 1; c < n; ++c) {
        const auto sim = EstimateSim3d({model_xyz[a], model_xyz[b], model_xyz[c]},
                                       {local_xyz[a], local_xyz[b], local_xyz[c]});
        if (!sim) continue;
        const double median = Median(residuals_of(*sim));
        if (median < best_median) best_median = median, best = sim;
      }
  if (!best) return {};
  *gsd_m = options.gsd_m > 0 ? options.gsd_m : EstimateGsd(rec) * best->scale;
  std::vector<double> r = residuals_of(*best);
  std::vector<Eigen::Vector3d> in_model, in_local;
  for (size_t i = 0; i < n; ++i)
    if (r[i] <= std::max(options.outlier_ratio * best_median, options.outlier_min_gsd * *gsd_m)) {
      in_model.push_back(model_xyz[i]);
      in_local.push_back(local_xyz[i]);
    }
  if (in_model.size() >= kMinControlPoints)
    if (const auto refit = EstimateSim3d(in_model, in_local)) r = residuals_of(*refit);
  const double median = Median(r);
  std::map<std::string, double> out;
  for (size_t i = 0; i < n; ++i)
    if (r[i] > options.outlier_ratio * median && r[i] > options.outlier_min_gsd * *gsd_m) out[names[i]] = r[i];
  return out;
}

std::string FormatLength(double m, double gsd_m) {
  char buf[96];
  std::snprintf(buf, sizeof(buf), "%.3f m (%.1f GSD)", m, gsd_m > 0 ? m / gsd_m : 0.0);
  return buf;
}

}  // namespace

GeoreferenceResult GeoreferenceWithGcps(const Reconstruction& rec, const GcpList& gcps,
                                        const std::vector<std::string>& control_names,
                                        const GeoreferenceOptions& options) {
  options.Check();
  GeoreferenceResult result;
  GeoreferenceReport& report = result.report;
  report.mode = "gcp";
  std::vector<ResolvedGcp> resolved = ResolveGcps(rec, gcps, control_names, options.gcp_image_long_side_px,
                                                  &report.frame, &report.warnings);
  const std::map<std::string, std::string> checks = CheckGcpTriangulations(rec, options, &resolved, &report);
  double gsd_m = 0;
  const std::map<std::string, double> outliers = FindControlOutliers(rec, resolved, options, &gsd_m);
  // Flagged GCPs, name -> reason: control points by either rule, check points by the checks.
  std::map<std::string, std::string> flags, control_flags;
  size_t num_control = 0;
  for (const auto& g : resolved) {
    num_control += g.control;
    auto it = checks.find(g.name);
    if (it != checks.end()) (g.control ? control_flags : flags)[g.name] = it->second;
  }
  for (const auto& [name, residual_m] : outliers) {
    std::ostringstream s;
    s << "off by " << FormatLength(residual_m, gsd_m) << " from the similarity fitted robustly to the control points (more than "
      << options.outlier_ratio << "x their median and " << options.outlier_min_gsd
      << " GSD): probably a wrong surveyed coordinate or image measurement";
    std::string& reason = control_flags[name];
    reason = reason.empty() ? s.str() : reason + "; " + s.str();
  }
  const bool refit = !control_flags.empty() && options.refit_without_flagged &&
                     num_control - control_flags.size() >= kMinControlPoints;
  for (const auto& [name, reason] : control_flags) {
    report.warnings.push_back("control point '" + name + "' is " + (outliers.count(name) ? "" : "flagged: ") + reason +
                              "; " +
                              (refit ? "left out of the adjustment (listed as a flagged control point)"
                                     : "kept (fewer than 3 control points would remain), the model may be distorted"));
  }
  for (const auto& [name, reason] : flags)
    report.warnings.push_back("check point '" + name + "' is flagged: " + reason +
                              "; listed, and left out of the check-point statistics");
  flags.insert(control_flags.begin(), control_flags.end());
  if (refit)
    for (auto& g : resolved)
      if (control_flags.count(g.name) > 0) g.control = false;
  if (!AdjustToControlPoints(rec, resolved, options, flags, &result)) return result;
  if (report.ba_run && report.ba.final_rmse_px > std::max(3 * report.ba.initial_rmse_px, report.ba.initial_rmse_px + 2)) {
    std::ostringstream s;
    s << "the absolute BA raised the reprojection RMSE from " << report.ba.initial_rmse_px << " to "
      << report.ba.final_rmse_px << " px: the control points disagree with the model (a wrong control point?)";
    report.warnings.push_back(s.str());
  }
  if (!control_flags.empty()) {
    // Left out of the adjustment, they were compared as check points: list them as control points.
    auto& checks_list = report.check_points;
    for (auto it = checks_list.begin(); it != checks_list.end();) {
      if (control_flags.count(it->name) == 0) {
        ++it;
        continue;
      }
      report.control_points.push_back(*it);
      it = checks_list.erase(it);
    }
    for (auto& r : report.control_points)
      if (control_flags.count(r.name) > 0) r.flagged = r.control = true;
    for (const auto& [name, reason] : control_flags) report.flagged_control_points.push_back(name);
    report.refit_without_flagged = refit;
  }
  for (const auto& r : report.check_points)
    if (r.flagged) report.flagged_check_points.push_back(r.name);
  report.control_stats = ComputeResidualStatistics(report.control_points);
  report.check_stats = ComputeResidualStatistics(report.check_points);
  report.success = true;
  report.message = FormatStats("check points", report.check_stats) + "; " +
                   FormatStats("control points", report.control_stats);
  if (!control_flags.empty())
    report.message += "; " + std::to_string(control_flags.size()) + " control point(s) flagged";
  if (!report.flagged_check_points.empty())
    report.message += "; " + std::to_string(report.flagged_check_points.size()) + " check point(s) flagged";
  return result;
}

GeoreferenceResult GeoreferenceWithGps(const Reconstruction& rec,
                                       const std::map<image_t, Eigen::Vector3d>& gps_lat_lon_alt,
                                       const GeoreferenceOptions& options) {
  options.Check();
  GeoreferenceResult result;
  GeoreferenceReport& report = result.report;
  report.mode = "gps";
  result.model = rec;
  std::vector<image_t> ids;
  std::vector<Eigen::Vector3d> wgs84, centers;
  for (const auto& [id, lla] : gps_lat_lon_alt) {
    auto it = rec.images.find(id);
    if (it == rec.images.end() || !it->second.registered || !lla.allFinite()) continue;
    ids.push_back(id);
    wgs84.push_back(lla);
    centers.push_back(ProjectionCenter(it->second.cam_from_world));
  }
  if (ids.size() < 3) {
    report.message = std::to_string(ids.size()) + " registered image(s) have a GPS position; at least 3 are needed";
    return result;
  }
  const std::vector<Eigen::Vector3d> gps_local = Wgs84ToLocalFrame(wgs84, options.gps_crs, &report.frame);
  RansacOptions ransac_options = options.gps_ransac;
  RansacReport<Sim3d> ransac = EstimateSim3dRansac(centers, gps_local, ransac_options);
  const auto distances = [&](const Sim3d& sim, bool inliers_only) {
    std::vector<double> d;
    for (size_t i = 0; i < centers.size(); ++i)
      if (!inliers_only || ransac.inlier_mask[i]) d.push_back((sim * centers[i] - gps_local[i]).norm());
    return d;
  };
  // For isotropic Gaussian noise the norm of a 3D residual has its median at 1.538 sigma and its
  // 99th percentile at 3.368 sigma: 2.19 x the median.
  constexpr double kMedianSigmas = 1.538, kPercentile99OverMedian = 2.19;
  for (int round = 0; ransac.success && round < 5; ++round) {
    const double wanted =
        std::min(options.gps_max_inlier_m, kPercentile99OverMedian * Median(distances(ransac.model, false)));
    if (!(wanted > 1.05 * ransac_options.max_error)) break;
    ransac_options.max_error = wanted;
    RansacReport<Sim3d> wider = EstimateSim3dRansac(centers, gps_local, ransac_options);
    if (!wider.success) break;
    ransac = std::move(wider);
  }
  report.gps_inlier_m = ransac_options.max_error;
  if (ransac.success) report.gps_noise_sigma_m = Median(distances(ransac.model, true)) / kMedianSigmas;
  if (!ransac.success) {
    report.message = "no similarity between camera centres and GPS positions (RANSAC failed)";
    return result;
  }
  report.local_from_model = ransac.model;
  TransformReconstruction(ransac.model, &result.model);
  if (options.gps_priors_in_ba) {
    std::vector<CameraCenterPrior> priors;
    for (size_t i = 0; i < ids.size(); ++i) {
      if (ransac.inlier_mask[i]) priors.push_back({ids[i], gps_local[i], Eigen::Vector3d::Constant(options.gps_sigma_m)});
    }
    std::vector<ControlPointConstraint> none;
    report.ba_run = true;
    report.ba = AbsoluteBundleAdjust(options.ba, &none, priors, &result.model);
    if (!report.ba.success) {
      report.message = "absolute bundle adjustment failed: " + report.ba.message;
      return result;
    }
  }
  std::vector<PointResidual> inliers;
  for (size_t i = 0; i < ids.size(); ++i) {
    PointResidual r;
    r.name = rec.images.at(ids[i]).name;
    r.control = ransac.inlier_mask[i] != 0;
    r.valid = true;
    r.num_observations = 1;
    r.surveyed = gps_local[i];
    r.estimated = ProjectionCenter(result.model.images.at(ids[i]).cam_from_world);
    r.residual_m = r.estimated - r.surveyed;
    report.cameras.push_back(r);
    if (r.control) inliers.push_back(r);
  }
  report.camera_stats = ComputeResidualStatistics(inliers);
  report.gsd_m = options.gsd_m > 0 ? options.gsd_m : EstimateGsd(result.model);
  report.success = true;
  report.message = FormatStats("GPS inlier cameras", report.camera_stats) + " (" +
                   std::to_string(ids.size() - inliers.size()) + " outliers)";
  return result;
}

// ---- Outputs ----

namespace {

nlohmann::json Vec(const Eigen::Vector3d& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); }

double SafeGsd(const GeoreferenceReport& report) { return report.gsd_m > 0 ? report.gsd_m : 1.0; }

nlohmann::json StatsJson(const ResidualStatistics& s, double gsd_m) {
  return {{"count", s.count},
          {"max_abs_m", Vec(s.max_abs_m)},
          {"mean_abs_m", Vec(s.mean_abs_m)},
          {"std_abs_m", Vec(s.std_abs_m)},
          {"max_abs_gsd", Vec(s.max_abs_m / gsd_m)},
          {"mean_abs_gsd", Vec(s.mean_abs_m / gsd_m)},
          {"std_abs_gsd", Vec(s.std_abs_m / gsd_m)},
          {"rmse_3d_m", s.rmse_3d_m}};
}

nlohmann::json ResidualsJson(const std::vector<PointResidual>& list, const GeoreferenceReport& report) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& r : list) {
    nlohmann::json j = {{"name", r.name}, {"valid", r.valid}, {"num_observations", r.num_observations},
                        {"surveyed_crs", Vec(report.frame.ToCrs(r.surveyed))}};
    if (r.valid) {
      j["estimated_crs"] = Vec(report.frame.ToCrs(r.estimated));
      j["residual_m"] = Vec(r.residual_m);
      j["residual_gsd"] = Vec(r.residual_m / SafeGsd(report));
    }
    if (report.mode == "gps") {
      j["inlier"] = r.control;
    } else {
      j["flagged"] = r.flagged;
      if (r.flagged) j["flag_reason"] = r.flag_reason;
      if (r.valid) {
        j["max_reprojection_px"] = r.max_reprojection_px;
        j["max_ray_angle_deg"] = r.max_ray_angle_deg;
        j["sigma_per_px_gsd"] = r.sigma_per_px_gsd;
      }
    }
    out.push_back(j);
  }
  return out;
}

// Outputs are written to PATH.tmp and renamed over PATH by CloseAndCommit, so an interrupted
// run never leaves a half-written file (a truncated report.json would block the rerun).
std::ofstream OpenForWriting(const std::string& path) {
  std::ofstream out(path + ".tmp");
  if (!out) throw InputError("cannot write '" + path + ".tmp'");
  return out;
}

void CloseAndCommit(std::ofstream* out, const std::string& path) {
  out->close();
  if (!*out) throw InputError("error writing '" + path + ".tmp'");
  std::error_code ec;
  std::filesystem::rename(path + ".tmp", path, ec);
  if (ec) throw InputError("cannot rename '" + path + ".tmp' to '" + path + "': " + ec.message());
}

}  // namespace

void WriteOffsetFile(const LocalFrame& frame, const std::string& path) {
  std::ofstream out = OpenForWriting(path);
  char buf[128];
  std::snprintf(buf, sizeof(buf), "%.6f %.6f %.6f\n", frame.offset.x(), frame.offset.y(), frame.offset.z());
  out << frame.crs << "\n" << buf;
  CloseAndCommit(&out, path);
}

LocalFrame ReadOffsetFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError("cannot open offset file '" + path + "'");
  LocalFrame frame;
  std::string numbers;
  if (!std::getline(in, frame.crs) || frame.crs.empty() || !std::getline(in, numbers)) {
    throw InputError(path + ": expected a CRS line and an 'x y z' offset line");
  }
  std::istringstream s(numbers);
  std::string extra;
  if (!(s >> frame.offset.x() >> frame.offset.y() >> frame.offset.z()) || (s >> extra) || !frame.offset.allFinite()) {
    throw InputError(path + ":2: expected three finite numbers 'x y z'");
  }
  return frame;
}

void WriteResidualsCsv(const GeoreferenceReport& report, const std::string& path) {
  std::ofstream out = OpenForWriting(path);
  out << "name,type,valid,num_observations,surveyed_x,surveyed_y,surveyed_z,estimated_x,estimated_y,estimated_z,"
         "dx_m,dy_m,dz_m,dx_gsd,dy_gsd,dz_gsd,max_reprojection_px,max_ray_angle_deg,sigma_per_px_gsd,flag\n";
  const double gsd = SafeGsd(report);
  auto rows = [&](const std::vector<PointResidual>& list, const char* type, const char* other_type) {
    char buf[512];
    for (const auto& r : list) {
      const Eigen::Vector3d s = report.frame.ToCrs(r.surveyed), e = report.frame.ToCrs(r.estimated);
      const Eigen::Vector3d d = r.residual_m, g = r.residual_m / gsd;
      if (r.valid) {
        std::snprintf(buf, sizeof(buf), ",%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.3f,%.3f,%.3f,%.2f,%.2f,%.2f,",
                      s.x(), s.y(), s.z(), e.x(), e.y(), e.z(), d.x(), d.y(), d.z(), g.x(), g.y(), g.z(),
                      r.max_reprojection_px, r.max_ray_angle_deg, r.sigma_per_px_gsd);
      } else {
        std::snprintf(buf, sizeof(buf), ",%.4f,%.4f,%.4f,,,,,,,,,,,,,", s.x(), s.y(), s.z());
      }
      const std::string row_type = r.flagged ? std::string(type) + "_flagged"
                                   : other_type != nullptr && !r.control ? other_type
                                                                         : type;
      // The reason is free text: commas and quotes would break the row, so it is quoted.
      std::string reason = r.flag_reason;
      for (size_t k = 0; (k = reason.find('"', k)) != std::string::npos; k += 2) reason.insert(k, "\"");
      out << r.name << "," << row_type << "," << (r.valid ? 1 : 0) << "," << r.num_observations << buf
          << (reason.empty() ? "" : "\"" + reason + "\"") << "\n";
    }
  };
  rows(report.control_points, "control", nullptr);
  rows(report.check_points, "check", nullptr);
  rows(report.cameras, "gps_inlier", "gps_outlier");
  CloseAndCommit(&out, path);
}

void WriteAccuracyCsv(const GeoreferenceReport& report, const std::string& path) {
  std::ofstream out = OpenForWriting(path);
  out << "set,unit,count,max_x,max_y,max_z,mean_x,mean_y,mean_z,std_x,std_y,std_z,flagged\n";
  auto row = [&](const char* set, const ResidualStatistics& s, const std::string& flagged = "") {
    for (const char* unit : {"m", "gsd"}) {
      const double k = unit[0] == 'm' ? 1.0 : 1.0 / SafeGsd(report);
      const Eigen::Vector3d mx = s.max_abs_m * k, mn = s.mean_abs_m * k, sd = s.std_abs_m * k;
      char buf[256];
      std::snprintf(buf, sizeof(buf), ",%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,", mx.x(), mx.y(), mx.z(), mn.x(),
                    mn.y(), mn.z(), sd.x(), sd.y(), sd.z());
      out << set << "," << unit << "," << s.count << buf << flagged << "\n";
    }
  };
  if (report.mode == "gps") {
    row("gps_cameras", report.camera_stats);
  } else {
    row("check_points", report.check_stats);
    row("control_points", report.control_stats);
    if (!report.flagged_control_points.empty()) {
      std::vector<PointResidual> flagged;
      for (PointResidual r : report.control_points)
        if (r.flagged) {
          r.flagged = false;  // counted in this set
          flagged.push_back(r);
        }
      std::string names;
      for (const auto& n : report.flagged_control_points) names += (names.empty() ? "" : ";") + n;
      row("flagged_control_points", ComputeResidualStatistics(flagged), names);
    }
  }
  CloseAndCommit(&out, path);
}

std::string GeoreferenceReportJson(const GeoreferenceReport& report) {
  const Sim3d& sim = report.local_from_model;
  const double gsd = SafeGsd(report);
  nlohmann::json j = {
      {"mode", report.mode},
      {"success", report.success},
      {"message", report.message},
      {"crs", report.frame.crs},
      {"offset", Vec(report.frame.offset)},
      {"gsd_m", report.gsd_m},
      {"local_from_model",
       {{"scale", sim.scale},
        {"rotation_wxyz", {sim.rotation.w(), sim.rotation.x(), sim.rotation.y(), sim.rotation.z()}},
        {"translation", Vec(sim.translation)}}},
      {"absolute_ba",
       {{"run", report.ba_run},
        {"success", report.ba.success},
        {"initial_rmse_px", report.ba.initial_rmse_px},
        {"final_rmse_px", report.ba.final_rmse_px},
        {"num_iterations", report.ba.num_iterations},
        {"num_residuals", report.ba.num_residuals},
        {"time_s", report.ba.time_s}}},
      {"warnings", report.warnings}};
  if (report.mode == "gps") {
    j["cameras"] = ResidualsJson(report.cameras, report);
    j["accuracy"] = {{"gps_cameras", StatsJson(report.camera_stats, gsd)}};
    j["gps_inlier_m"] = report.gps_inlier_m;
    j["gps_noise_sigma_m"] = report.gps_noise_sigma_m;
  } else {
    j["control_points"] = ResidualsJson(report.control_points, report);
    j["flagged_control_points"] = report.flagged_control_points;
    j["refit_without_flagged"] = report.refit_without_flagged;
    j["flagged_check_points"] = report.flagged_check_points;
    j["dropped_observations"] = report.dropped_observations;
    j["check_points"] = ResidualsJson(report.check_points, report);
    j["accuracy"] = {{"check_points", StatsJson(report.check_stats, gsd)},
                     {"control_points", StatsJson(report.control_stats, gsd)}};
  }
  return j.dump(2);
}

void WriteGeoreferenceOutputs(const std::string& dir, const GeoreferenceResult& result, ColmapFormat format) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw InputError("cannot create output folder '" + dir + "': " + ec.message());
  const std::filesystem::path root(dir);
  WriteColmapModel(result.model, root.string(), format);
  WriteOffsetFile(result.report.frame, (root / "offset.txt").string());
  WriteResidualsCsv(result.report, (root / "residuals.csv").string());
  WriteAccuracyCsv(result.report, (root / "accuracy.csv").string());
  const std::string report_path = (root / "report.json").string();
  nlohmann::json report = nlohmann::json::object();
  if (std::ifstream in(report_path); in) {
    report = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
    if (report.is_discarded() || !report.is_object()) {
      throw InputError("'" + report_path + "' exists but is not a JSON object; not overwriting it");
    }
  }
  report["georef"] = nlohmann::json::parse(GeoreferenceReportJson(result.report));
  std::ofstream out = OpenForWriting(report_path);
  out << report.dump(2) << "\n";
  CloseAndCommit(&out, report_path);
}

}  // namespace psfm
