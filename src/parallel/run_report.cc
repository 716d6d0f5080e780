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

nlohmann::json MergeReportToJson(const MergeReport& r) {
  nlohmann::json merges = nlohmann::json::array();
  for (const MergeStep& s : r.merges)
    merges.push_back({{"cluster", s.name},
                      {"round", s.round},
                      {"common_points", s.num_common_points},
                      {"inliers", s.num_inliers},
                      {"rms_error_px", s.rms_error_px},
                      {"scale", s.ref_from_source.scale},
                      {"new_images", s.fuse.num_new_images},
                      {"fused_points", s.fuse.num_merged_points},
                      {"new_points", s.fuse.num_new_points}});
  nlohmann::json unmerged = nlohmann::json::object();
  for (const auto& [name, why] : r.unmerged) unmerged[name] = why;
  nlohmann::json details = nlohmann::json::object();
  for (const auto& [name, a] : r.unmerged_details)
    details[name] = {{"reason", a.message},
                     {"common_points", a.num_common_points},
                     {"one_to_one_common_points", a.num_unique_common_points},
                     {"similarity_inliers", a.num_inliers},
                     {"inlier_rms_error_px", a.rms_error_px},
                     {"median_error_px", a.median_error_px},
                     {"scale", a.scale},
                     {"loose_threshold_px", a.loose_threshold_px},
                     {"loose_inliers", a.num_loose_inliers},
                     {"loose_median_error_px", a.loose_median_error_px}};
  return {{"success", r.success},
          {"message", r.message},
          {"merges", merges},
          {"unmerged", unmerged},
          {"unmerged_details", details},
          {"failed_attempts", r.num_failed_attempts},
          {"retry_rounds", r.num_retry_rounds},
          {"resected_images", r.register_remaining.registered},
          {"resection_new_points", r.register_remaining.num_new_points},
          {"track_completion",
           {{"pairs", r.track_completion.num_pairs},
            {"matches", r.track_completion.num_matches},
            {"merged_points", r.track_completion.num_merged},
            {"continued_observations", r.track_completion.num_continued},
            {"created_points", r.track_completion.num_created},
            {"points_before", r.track_completion.num_points_before},
            {"points_after", r.track_completion.num_points_after},
            {"time_s", r.track_completion.time_s}}},
          {"final_ba",
           {{"success", r.final_ba.success},
            {"initial_rmse_px", r.final_ba.initial_rmse_px},
            {"final_rmse_px", r.final_ba.final_rmse_px},
            {"iterations", r.final_ba.num_iterations},
            {"solver", r.final_ba.solver},
            {"covisibility", r.final_ba.covisibility},
            {"time_s", r.final_ba.time_s}}},
          {"principal_point",
           {{"refined", r.principal_point.refined},
            {"trial",
             {{"tried", r.principal_point.last_trial.tried},
              {"kept", r.principal_point.last_trial.kept},
              {"images", r.principal_point.last_trial.num_images},
              {"rmse_before_px", r.principal_point.last_trial.rmse_before_px},
              {"rmse_after_px", r.principal_point.last_trial.rmse_after_px},
              {"iterations", r.principal_point.last_trial.num_iterations},
              {"reason", r.principal_point.last_trial.reason}}}}},
          {"common_point_queries", r.num_common_point_queries},
          {"matches_loaded", r.num_matches_loaded},
          {"query_io",
           {{"rows_read", r.query_rows_read},
            {"bytes_read", r.query_bytes_read},
            {"max_rows_per_query", r.max_query_rows_read},
            {"max_bytes_per_query", r.max_query_bytes_read}}},
          {"match_source_io",
           {{"index_rows", r.io.index_rows},
            {"index_bytes", r.io.index_bytes},
            {"rows_read", r.io.rows_read},
            {"bytes_read", r.io.bytes_read},
            {"cache_hits", r.io.cache_hits},
            {"queries", r.io.num_queries},
            {"max_rows_per_query", r.io.max_rows_per_query},
            {"peak_cache_bytes", r.io.peak_cache_bytes}}},
          {"time_s", r.time_s},
          {"time_common_points_s", r.time_common_points_s},
          {"time_alignment_s", r.time_alignment_s},
          {"peak_memory_bytes", r.peak_memory_bytes}};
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
