// Geo-referencing of a reconstruction (paper section IV-E.2, Table 3, Fig. 15).
//   With GCPs: triangulate every GCP from its image observations in the unreferenced model,
//   align the model to the control points by a similarity (Umeyama, paper Eq. 7), run the
//   absolute BA (absolute_ba.h) with the control points as position constraints, then
//   triangulate every GCP again in the adjusted model; check points never enter the
//   adjustment and are only compared: residual = triangulated - surveyed, per axis.
//   GPS only: robust similarity (RANSAC) from camera centres to the GPS positions, optionally
//   an absolute BA with camera-centre priors, and the GPS residuals per image.
// Everything runs on a copy of the input in a local metric frame (coordinates.h): the result
// model is in CRS - offset coordinates. Bad input throws InputError naming the point, image or
// file; expected failures (degenerate geometry) give report.success = false.
#pragma once

#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "ba/absolute_ba.h"
#include "core/fields.h"
#include "geometry/ransac.h"
#include "geometry/rigid.h"
#include "geometry/triangulation.h"
#include "georef/coordinates.h"
#include "georef/gcp.h"
#include "scene/colmap_io.h"
#include "scene/scene.h"

namespace psfm {

constexpr size_t kMinControlPoints = 3;

struct GeoreferenceOptions {
  double gcp_sigma_m = 0.02;        // std dev of surveyed control-point coordinates, metres (BA weight)
  double gps_sigma_m = 3.0;         // std dev of GPS camera positions, metres (BA weight)
  bool gps_priors_in_ba = true;     // GPS mode: absolute BA with camera-centre priors after the similarity
  bool run_ba = true;               // GCP mode: absolute BA after the similarity (false: similarity only)
  double gsd_m = 0;                 // GSD for the report's GSD columns, metres; 0: median from the model
  // Long side, in pixels, of the images the GCP file's pixel coordinates were measured on, when
  // those were resized copies (older OpenDroneMap runs resized to 2400 px before GCP picking);
  // coordinates are scaled by (the camera's long side) / this. 0: full-resolution coordinates.
  double gcp_image_long_side_px = 0;
  std::string gps_crs;              // GPS mode: metric CRS definition; empty: UTM zone of the mean position
  RansacOptions gps_ransac;         // GPS mode: max_error is the inlier distance in metres
  // GPS mode: the inlier distance adapts to the GPS's own noise. gps_ransac.max_error assumes
  // a few metres; a camera's built-in receiver without a fix wanders by tens of metres, and a
  // fixed threshold then keeps the few images that happen to agree, fitting the frame to them.
  // While 2.2 x the median camera-GPS distance of all images (for isotropic Gaussian noise the
  // 99th percentile of the distance over its median) exceeds the threshold, RANSAC is run again
  // at that distance, up to gps_max_inlier_m (= gps_ransac.max_error: a fixed threshold). The
  // distance used and the noise it implies are reported (GeoreferenceReport::gps_inlier_m,
  // gps_noise_sigma_m).
  double gps_max_inlier_m = 100.0;  // cap of the adaptive inlier distance, metres (>= gps_ransac.max_error)
  TriangulationOptions triangulation;  // GCP triangulation (angle in degrees)
  // GCP mode, with 4 or more control points: a control point whose residual from a similarity
  // fitted robustly to all of them (least median over every triple, before the BA, which
  // would absorb a wrong point into the model) exceeds both outlier_ratio x the median
  // residual and outlier_min_gsd GSDs is flagged (a wrong survey coordinate or image
  // measurement) and warned about by name.
  double outlier_ratio = 5.0;          // x the median control-point residual
  double outlier_min_gsd = 3.0;        // GSD
  // Flagged control points are left out of the similarity + BA (when at least 3 remain), so
  // that one bad point does not distort the model; they are still listed (flagged) with their
  // residual against the adjusted model.
  bool refit_without_flagged = true;
  // Checks of every GCP's triangulation in the model (issue 13). An observation reprojecting
  // farther than gcp_max_error_px (full-resolution pixels, times the resize factor when
  // gcp_image_long_side_px is set: the marks were picked that coarsely) disagrees: with 3 or more
  // observations the worst (by leaving each out in turn) is dropped and warned about, while the
  // rest still disagree and 2 remain; a GCP whose observations still disagree is flagged. A GCP
  // whose position moves by more than gcp_weak_sigma_gsd GSD per pixel of image error (the
  // largest axis of its linearised triangulation covariance: near-parallel rays) has a weak ray
  // geometry and is flagged too. Flagged check points are listed with the reason and left out
  // of the statistics; flagged control points are left out of the adjustment when 3 others remain.
  // Two rays at an angle a give about sqrt(2) / sin(a) GSD per pixel: 5 GSD flags a GCP seen in
  // two images whose rays meet at less than about 16 degrees.
  double gcp_max_error_px = 4.0;
  double gcp_weak_sigma_gsd = 5.0;
  AbsoluteBundleAdjustmentOptions ba;
  GeoreferenceOptions() {
    gps_ransac.max_error = 10.0;  // metres: a few GPS sigmas
    triangulation.min_angle_deg = 1.0;
  }
  void Check() const;  // throws InputError naming the bad field
};

// The field list (core/fields.h): CLI flags (psfm georef, psfm reconstruct --gcp-image-size),
// round-trip test. Check() names fields as "GeoreferenceOptions.<member>".
PSFM_VISIT_FIELDS(GeoreferenceOptions) {
  PSFM_FIELD(gcp_sigma_m);
  PSFM_FIELD(gps_sigma_m);
  PSFM_FIELD(gps_priors_in_ba);
  PSFM_FIELD(run_ba);
  PSFM_FIELD(gsd_m);
  PSFM_FIELD(gcp_image_long_side_px);
  PSFM_FIELD(gps_crs);
  PSFM_FIELD(gps_ransac);
  PSFM_FIELD(gps_max_inlier_m);
  PSFM_FIELD(triangulation);
  PSFM_FIELD(outlier_ratio);
  PSFM_FIELD(outlier_min_gsd);
  PSFM_FIELD(refit_without_flagged);
  PSFM_FIELD(gcp_max_error_px);
  PSFM_FIELD(gcp_weak_sigma_gsd);
  PSFM_FIELD(ba);
}

// One GCP (or, in GPS mode, one image's GPS position) compared with the model.
struct PointResidual {
  std::string name;                                      // GCP name or image name
  bool control = false;                                  // GCP used as a constraint / GPS inlier
  bool valid = false;                                    // triangulated (GCPs); always true for GPS
  bool flagged = false;                                  // control point far off the others (see
                                                         // outlier_ratio), or a GCP failing the
                                                         // triangulation checks (see
                                                         // gcp_max_error_px); not in the statistics
  std::string flag_reason;                               // why it is flagged (empty: not flagged)
  size_t num_observations = 0;                           // registered images seeing the GCP (used)
  // GCP triangulation in the model compared (0 when not triangulated or in GPS mode):
  double max_reprojection_px = 0;                        // largest reprojection error of its observations
  double max_ray_angle_deg = 0;                          // largest angle between two of its rays
  double sigma_per_px_gsd = 0;                           // position std. dev. per pixel of image error, GSD
  Eigen::Vector3d surveyed = Eigen::Vector3d::Zero();    // local frame, metres
  Eigen::Vector3d estimated = Eigen::Vector3d::Zero();   // local frame, metres
  Eigen::Vector3d residual_m = Eigen::Vector3d::Zero();  // estimated - surveyed, metres
};

// Table 3's columns: max, mean and std. dev. of |X|, |Y|, |Z| (metres) over the valid points
// that are not flagged.
struct ResidualStatistics {
  size_t count = 0;
  Eigen::Vector3d max_abs_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d mean_abs_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d std_abs_m = Eigen::Vector3d::Zero();  // sample std. dev. (n - 1); 0 for n < 2
  double rmse_3d_m = 0;                                 // sqrt(mean |r|^2)
};
ResidualStatistics ComputeResidualStatistics(const std::vector<PointResidual>& residuals);

struct GeoreferenceReport {
  bool success = false;
  std::string message;       // why it failed, or a one-line summary
  std::string mode;          // "gcp" or "gps"
  LocalFrame frame;          // result coordinates = CRS - frame.offset
  Sim3d local_from_model;    // the initial similarity
  double gsd_m = 0;          // used for the GSD columns
  std::vector<PointResidual> control_points;  // GCP mode
  std::vector<PointResidual> check_points;    // GCP mode
  std::vector<PointResidual> cameras;         // GPS mode: one per registered image with GPS
  double gps_inlier_m = 0;       // GPS mode: the RANSAC inlier distance used (after adapting), metres
  double gps_noise_sigma_m = 0;  // GPS mode: per-axis GPS noise implied by the inliers' median
                                 // camera-GPS distance (/ 1.538, the median of a 3D Gaussian's norm)
  ResidualStatistics control_stats, check_stats, camera_stats;
  bool ba_run = false;
  BundleAdjustmentSummary ba;
  std::vector<std::string> warnings;  // e.g. a check point that could not be triangulated
  std::vector<std::string> flagged_control_points;  // names (see GeoreferenceOptions::outlier_ratio)
  std::vector<std::string> flagged_check_points;    // names (see GeoreferenceOptions::gcp_max_error_px)
  std::vector<std::string> dropped_observations;    // "gcp: image" observations that disagreed
  bool refit_without_flagged = false;  // they were left out of the adjustment
};

struct GeoreferenceResult {
  Reconstruction model;  // the geo-referenced copy (local frame)
  GeoreferenceReport report;
};

// GCP mode. control_names lists the control points (>= 3, all present in gcps); every other
// GCP is a check point. InputError for: unknown CRS, a control name not in the GCP file, fewer
// than 3 control points, an ambiguous GCP image name (matched by full name, else by a unique
// basename), a control point seen in fewer than 2 registered images or that cannot be
// triangulated. Warned about in report.warnings instead: an observation on an image that is
// not in the model (ignored), a check point seen in fewer than 2 registered images (listed
// as not valid, left out of the statistics), and a control point far off the others after the
// BA (flagged; see GeoreferenceOptions::outlier_ratio), a GCP observation that disagrees with
// the others (dropped), a GCP whose observations disagree or whose rays are nearly parallel
// (flagged; see GeoreferenceOptions::gcp_max_error_px), and a BA whose reprojection RMSE rises
// far above its initial value (control points that disagree with the model).
GeoreferenceResult GeoreferenceWithGcps(const Reconstruction& rec, const GcpList& gcps,
                                        const std::vector<std::string>& control_names,
                                        const GeoreferenceOptions& options);

// GPS mode. gps_lat_lon_alt: WGS84 (latitude deg, longitude deg, altitude m) per image id
// (images missing from the model or unregistered are ignored). report.success = false when
// fewer than 3 registered images have GPS or RANSAC finds no similarity.
GeoreferenceResult GeoreferenceWithGps(const Reconstruction& rec,
                                       const std::map<image_t, Eigen::Vector3d>& gps_lat_lon_alt,
                                       const GeoreferenceOptions& options);

// Median ground sampling distance of the model, metres per pixel: per registered image the
// median depth of its 3D points over the mean focal length, then the median over images.
double EstimateGsd(const Reconstruction& rec);

// ---- Outputs ----

// offset.txt: the CRS definition on the first line, then the offset "x y z" (metres), so
// CRS = local + offset. ReadOffsetFile throws InputError naming the file when malformed.
void WriteOffsetFile(const LocalFrame& frame, const std::string& path);
LocalFrame ReadOffsetFile(const std::string& path);
// residuals.csv: one row per GCP (type control/check) or GPS camera (type gps_inlier /
// gps_outlier; a flagged GCP is control_flagged / check_flagged): surveyed and estimated CRS
// coordinates, residuals in metres and in GSD, the GCP's triangulation (largest reprojection
// error in px, largest ray angle in degrees, position std. dev. per pixel in GSD) and the
// reason it is flagged (quoted; empty when not flagged).
void WriteResidualsCsv(const GeoreferenceReport& report, const std::string& path);
// accuracy.csv: Table 3's columns (max, mean, std of |X| |Y| |Z|) per point set, in metres
// and in GSD; with flagged control points also a flagged_control_points set, whose rows name
// them in a last column "flagged" (empty on the other rows).
void WriteAccuracyCsv(const GeoreferenceReport& report, const std::string& path);
// The report as JSON text (the "georef" section of report.json).
std::string GeoreferenceReportJson(const GeoreferenceReport& report);
// Writes into dir (created if missing): the model in COLMAP format (colmap_io.h; CRS - offset
// coordinates), offset.txt, residuals.csv, accuracy.csv and report.json, whose "georef" key
// is replaced when the file exists already (other keys are kept). InputError on I/O failure.
void WriteGeoreferenceOutputs(const std::string& dir, const GeoreferenceResult& result, ColmapFormat format);

}  // namespace psfm
