#include "parallel/gps_alignment.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <map>

#include <Eigen/SVD>

#include "core/check.h"
#include "parallel/fields_json.h"
#include "geometry/geodesy.h"

namespace psfm {
namespace {

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// Ratio of the second to the first singular value of the centred horizontal positions.
double SpreadRatio(const std::vector<Eigen::Vector3d>& enu) {
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& p : enu) mean += p.head<2>();
  mean /= static_cast<double>(enu.size());
  Eigen::MatrixXd a(enu.size(), 2);
  for (size_t i = 0; i < enu.size(); ++i) a.row(static_cast<Eigen::Index>(i)) = (enu[i].head<2>() - mean).transpose();
  const Eigen::Vector2d s = Eigen::JacobiSVD<Eigen::MatrixXd>(a).singularValues();
  return s(0) > 0 ? s(1) / s(0) : 0;
}

}  // namespace

void GpsAlignmentOptions::Check() const {
  if (!(prior_sigma_m >= 0)) throw InputError("GpsAlignmentOptions.prior_sigma_m must be >= 0 (metres; 0: no GPS priors)");
  if (!(inlier_m > 0)) throw InputError("GpsAlignmentOptions.inlier_m must be > 0");
  if (!(max_inlier_m >= inlier_m)) throw InputError("GpsAlignmentOptions.max_inlier_m must be >= inlier_m");
  if (!(min_spread_ratio >= 0 && min_spread_ratio < 1))
    throw InputError("GpsAlignmentOptions.min_spread_ratio must be in [0, 1)");
}

GpsAlignmentReport AlignModelToGps(const std::vector<ImageRecord>& images, const GpsAlignmentOptions& options,
                                   int num_threads, Reconstruction* model) {
  options.Check();
  PSFM_CHECK(model != nullptr);
  GpsAlignmentReport report;
  if (!options.enabled) {
    report.message = "GPS alignment disabled";
    return report;
  }
  std::map<image_t, Eigen::Vector3d> gps;
  std::vector<Eigen::Vector3d> lla;
  for (const ImageRecord& image : images) {
    auto it = model->images.find(image.image_id);
    if (!image.HasGpsPrior() || it == model->images.end() || !it->second.registered) continue;
    gps[image.image_id] = image.gps_prior;
    lla.push_back(image.gps_prior);
  }
  report.num_images_with_gps = gps.size();
  if (gps.empty()) {
    report.message = "no registered image has GPS: model left in its own frame";
    return report;
  }
  report.attempted = true;
  if (gps.size() < 3) {
    report.message = std::to_string(gps.size()) + " registered image(s) with GPS, at least 3 needed: model left "
                     "in its own frame";
    return report;
  }
  const double spread = SpreadRatio(Wgs84ToEnuAtMean(lla));
  if (spread < options.min_spread_ratio) {
    report.message = "GPS positions nearly collinear (spread ratio " + std::to_string(spread) +
                     "): the roll about the line is unknown, model left in its own frame";
    return report;
  }
  GeoreferenceOptions georef;
  georef.gps_sigma_m = options.prior_sigma_m > 0 ? options.prior_sigma_m : georef.gps_sigma_m;
  georef.gps_priors_in_ba = options.prior_sigma_m > 0;
  georef.gps_crs = options.crs;
  georef.gps_ransac.max_error = options.inlier_m;
  georef.gps_max_inlier_m = options.max_inlier_m;
  georef.ba.num_threads = num_threads;
  GeoreferenceResult result = GeoreferenceWithGps(*model, gps, georef);
  report.georef = result.report;
  report.priors_in_ba = georef.gps_priors_in_ba;
  if (!result.report.success) {
    report.message = result.report.message + ": model left in its own frame";
    return report;
  }
  std::vector<double> horizontal, vertical;
  for (const PointResidual& r : result.report.cameras) {
    if (!r.control) continue;
    horizontal.push_back(r.residual_m.head<2>().norm());
    vertical.push_back(std::abs(r.residual_m.z()));
  }
  report.num_inliers = horizontal.size();
  report.inlier_distance_m = result.report.gps_inlier_m;
  report.gps_noise_sigma_m = result.report.gps_noise_sigma_m;
  report.median_horizontal_m = Median(horizontal);
  report.median_vertical_m = Median(vertical);
  *model = std::move(result.model);
  report.success = true;
  char buf[256];
  std::snprintf(buf, sizeof(buf),
                "%zu/%zu GPS inliers within %.1f m, median |camera - GPS| %.2f m horizontal, %.2f m vertical (GPS "
                "noise about %.1f m)%s",
                report.num_inliers, report.num_images_with_gps, report.inlier_distance_m, report.median_horizontal_m,
                report.median_vertical_m, report.gps_noise_sigma_m,
                report.priors_in_ba ? " (BA with GPS priors)" : "");
  report.message = buf;
  return report;
}

nlohmann::json GpsAlignmentReport::ToJson() const {
  nlohmann::json j = FieldToJson(*this);
  if (success) {
    j["crs"] = georef.frame.crs;
    j["offset"] = {georef.frame.offset.x(), georef.frame.offset.y(), georef.frame.offset.z()};
    j["georef"] = nlohmann::json::parse(GeoreferenceReportJson(georef));  // similarity, BA, per-image residuals
  }
  return j;
}

void WriteGpsAlignmentOutputs(const GpsAlignmentReport& report, const std::string& dir) {
  namespace fs = std::filesystem;
  const fs::path out(dir);
  if (!report.success) {
    // A previous run's pair (both files are psfm's) would describe a frame this model is not in.
    if (fs::exists(out / "offset.txt") && fs::exists(out / "gps_residuals.csv")) {
      fs::remove(out / "offset.txt");
      fs::remove(out / "gps_residuals.csv");
    }
    return;
  }
  for (const auto& [name, write] :
       std::vector<std::pair<std::string, std::function<void(const std::string&)>>>{
           {"offset.txt", [&](const std::string& p) { WriteOffsetFile(report.georef.frame, p); }},
           {"gps_residuals.csv", [&](const std::string& p) { WriteResidualsCsv(report.georef, p); }}}) {
    const std::string tmp = (out / (name + ".tmp")).string();
    write(tmp);
    fs::rename(tmp, out / name);
  }
}

}  // namespace psfm
