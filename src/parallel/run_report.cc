#include "parallel/run_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "core/check.h"
#include "parallel/fields_json.h"

namespace fs = std::filesystem;

namespace psfm {

void WriteTextFileAtomic(const std::string& path, const std::string& contents) {
  const fs::path target(path);
  const fs::path tmp = target.string() + ".tmp";
  std::error_code ec;
  if (fs::is_directory(target, ec)) throw InputError("cannot write " + path + ": it is a folder");
  if (target.has_parent_path()) {
    fs::create_directories(target.parent_path(), ec);
    if (ec) throw InputError("cannot write " + path + ": " + ec.message());
  }
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw InputError("cannot write " + tmp.string());
    out.write(contents.data(), static_cast<std::streamsize>(contents.size()));
    if (!out) throw InputError("cannot write " + tmp.string());
  }
  fs::rename(tmp, target, ec);
  if (ec) {
    fs::remove(tmp);
    throw InputError("cannot write " + path + ": " + ec.message());
  }
}

ModelMetrics ComputeModelMetrics(const Reconstruction& rec, size_t num_images, double time_s) {
  ModelMetrics m;
  m.time_s = time_s;
  Reconstruction copy = rec;
  m.mean_reprojection_error_px = UpdateReprojectionErrors(&copy);
  m.num_images = num_images;
  m.num_registered = NumRegisteredImages(rec);
  m.num_points3D = rec.points3D.size();
  m.num_observations = NumObservations(rec);
  m.mean_track_length = MeanTrackLength(rec);
  return m;
}

nlohmann::json StageToJson(const StageRecord& s) {
  nlohmann::json j = FieldToJson(s);
  j["peak_memory_mb"] = s.peak_memory_bytes / 1048576.0;
  return j;
}

nlohmann::json MetricsToJson(const ModelMetrics& m) {
  nlohmann::json j = FieldToJson(m);
  j["registered_ratio"] = m.num_images == 0 ? 0.0 : double(m.num_registered) / m.num_images;
  return j;
}

nlohmann::json MergeReportToJson(const MergeReport& r) { return ReportToJson(r); }

MergeReport MergeReportFromJson(const nlohmann::json& j) {
  MergeReport r;
  try {
    ReportFromJson(j, "merge", &r);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(std::string("merge report: ") + e.what());
  }
  return r;
}

namespace {

nlohmann::json IntrinsicsJson(const Camera& c) {
  return {{"focal_px", c.MeanFocal()}, {"fx", c.fx()}, {"fy", c.fy()}, {"cx", c.cx()}, {"cy", c.cy()},
          {"k1", c.params[kK1]}, {"k2", c.params[kK2]}, {"k3", c.params[kK3]}, {"p1", c.params[kP1]},
          {"p2", c.params[kP2]}};
}

}  // namespace

nlohmann::json IntrinsicsToJson(bool self_calibration, const std::vector<CameraCalibration>& cameras) {
  nlohmann::json out = {{"mode", self_calibration ? "self-calibrated" : "fixed"}, {"cameras", nlohmann::json::array()}};
  for (const CameraCalibration& c : cameras) {
    const double f0 = c.prior.MeanFocal(), f = c.current.MeanFocal();
    out["cameras"].push_back({{"camera_id", c.current.camera_id},
                              {"width", c.current.width},
                              {"height", c.current.height},
                              {"num_observations", c.num_observations},
                              {"refined", c.refined},
                              {"frozen", c.frozen},
                              {"reason", c.reason},
                              {"prior", IntrinsicsJson(c.prior)},
                              {"final", IntrinsicsJson(c.current)},
                              {"focal_change_px", f - f0},
                              {"focal_change_percent", f0 > 0 ? 100 * (f - f0) / f0 : 0.0},
                              {"principal_point_change_px", std::hypot(c.current.cx() - c.prior.cx(),
                                                                       c.current.cy() - c.prior.cy())}});
  }
  return out;
}

nlohmann::json MissingToJson(const std::map<image_t, std::string>& missing) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& [id, why] : missing) out.push_back({{"image_id", id}, {"reason", why}});
  return out;
}

}  // namespace psfm
