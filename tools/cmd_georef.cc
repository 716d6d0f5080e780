// psfm georef: geo-reference a sparse model with GCPs (OpenDroneMap gcp_list.txt) or, without
// GCPs, with the images' EXIF GPS from the workspace database.
#include <cstdio>
#include <map>
#include <memory>
#include <string>

#include "core/check.h"
#include "features/database.h"
#include "georef/gcp.h"
#include "georef/georeference.h"
#include "scene/colmap_io.h"
#include "tools/command.h"
#include "tools/field_flags.h"
#include "tools/gcp_inputs.h"
#include "tools/georef_plot.h"
#include "tools/option_flags.h"
#include "tools/output_guard.h"

namespace psfm::cli {
namespace {

struct GeorefCommandOptions {
  std::string model_dir;
  std::string gcp_path;
  std::string control_path;
  std::string database_path;
  std::string output_dir;
  bool text = false;
  GeoreferenceOptions georef;
};

void PrintStatsTable(const char* title, const ResidualStatistics& s, double gsd_m) {
  std::printf("%s (%zu points), GSD %.4f m\n", title, s.count, gsd_m);
  std::printf("        %-26s %-26s %-26s\n", "Max", "Mean", "Std.dev.");
  std::printf("        %8s %8s %8s %8s %8s %8s %8s %8s %8s\n", "|X|", "|Y|", "|Z|", "|X|", "|Y|", "|Z|", "|X|", "|Y|",
              "|Z|");
  for (int unit = 0; unit < 2; ++unit) {
    const double k = unit == 0 ? 1.0 : 1.0 / (gsd_m > 0 ? gsd_m : 1.0);
    const Eigen::Vector3d a = s.max_abs_m * k, b = s.mean_abs_m * k, c = s.std_abs_m * k;
    std::printf("  %-5s %8.3f %8.3f %8.3f %8.3f %8.3f %8.3f %8.3f %8.3f %8.3f\n", unit == 0 ? "m" : "GSD", a.x(), a.y(),
                a.z(), b.x(), b.y(), b.z(), c.x(), c.y(), c.z());
  }
}

void PrintPoints(const std::vector<PointResidual>& points, const char* kind) {
  for (const auto& r : points) {
    if (r.valid) {
      std::printf("  %-8s %-16s views %3zu  dX %8.3f  dY %8.3f  dZ %8.3f m  rays %5.1f deg  %5.1f GSD/px%s\n", kind,
                  r.name.c_str(), r.num_observations, r.residual_m.x(), r.residual_m.y(), r.residual_m.z(),
                  r.max_ray_angle_deg, r.sigma_per_px_gsd, r.flagged ? "  FLAGGED" : "");
    } else {
      std::printf("  %-8s %-16s views %3zu  not triangulated\n", kind, r.name.c_str(), r.num_observations);
    }
  }
}

std::map<image_t, Eigen::Vector3d> ReadGps(const std::string& database_path, const Reconstruction& model) {
  const Database database(database_path, DatabaseMode::kReadOnly);
  std::map<std::string, image_t> by_name;
  for (const auto& [id, image] : model.images) by_name[image.name] = id;
  std::map<image_t, Eigen::Vector3d> gps;
  for (const ImageRecord& record : database.ReadAllImages()) {
    auto it = by_name.find(record.name);
    if (it != by_name.end() && record.HasGpsPrior()) gps[it->second] = record.gps_prior;
  }
  return gps;
}

GeoreferenceResult Run(const GeorefCommandOptions& o, const GcpList& gcps, std::vector<std::string> control,
                       const Reconstruction& model) {
  if (!o.gcp_path.empty()) {
    if (o.control_path.empty()) {
      for (const auto& p : gcps.points) control.push_back(p.name);
      Warn("no --control list: all " + std::to_string(control.size()) +
           " GCPs are control points, so there are no check points to assess accuracy");
    }
    Info("geo-referencing with " + std::to_string(control.size()) + " control point(s) of " +
         std::to_string(gcps.points.size()) + " GCPs");
    return GeoreferenceWithGcps(model, gcps, control, o.georef);
  }
  const auto gps = ReadGps(o.database_path, model);
  Info("geo-referencing with the GPS positions of " + std::to_string(gps.size()) + " image(s)");
  return GeoreferenceWithGps(model, gps, o.georef);
}

int RunGeoref(const GeorefCommandOptions& o) {
  if (o.gcp_path.empty() == o.database_path.empty()) {
    throw InputError("give either --gcps (GCP mode) or --database (GPS mode)");
  }
  if (!o.control_path.empty() && o.gcp_path.empty()) throw InputError("--control needs --gcps");
  o.georef.Check();
  // Every input is read, and the output checked, before the model is loaded.
  RequireInputFolder("--model", o.model_dir);
  const GcpInputs gcp_inputs = ReadGcpInputs(o.gcp_path, o.control_path);
  if (o.gcp_path.empty()) RequireInputFile("--database", o.database_path);
  const GcpList& gcps = gcp_inputs.gcps;
  const std::vector<std::string>& control = gcp_inputs.control;
  const OutputFolderKind kind{"georef",
                              {"cameras.bin", "images.bin", "points3D.bin", "cameras.txt", "images.txt",
                               "points3D.txt", "offset.txt", "residuals.csv", "accuracy.csv", "report.json", "*.svg"},
                              {"offset.txt", "accuracy.csv", "report.json"}};
  CheckOutputFolder("--output", o.output_dir, kind, {o.model_dir, o.gcp_path, o.control_path, o.database_path});
  const Reconstruction model = ReadColmapModel(o.model_dir);
  Info("model: " + std::to_string(NumRegisteredImages(model)) + " images, " + std::to_string(model.points3D.size()) +
       " points");
  const GeoreferenceResult result = Run(o, gcps, control, model);
  const GeoreferenceReport& report = result.report;
  for (const auto& w : report.warnings) Warn(w);
  if (!report.success) {
    std::fprintf(stderr, "psfm georef: failed: %s\n", report.message.c_str());
    return 1;
  }
  MarkOutputFolder(o.output_dir, kind);
  WriteGeoreferenceOutputs(o.output_dir, result, o.text ? ColmapFormat::kText : ColmapFormat::kBinary);
  const std::vector<std::string> plots = WriteGeoreferencePlots(report, o.output_dir);
  if (report.ba_run) {
    Info("absolute BA: reprojection RMSE " + std::to_string(report.ba.initial_rmse_px) + " -> " +
         std::to_string(report.ba.final_rmse_px) + " px in " + std::to_string(report.ba.num_iterations) +
         " iterations");
  }
  std::printf("CRS %s, offset %.3f %.3f %.3f (model = CRS - offset)\n", report.frame.crs.c_str(),
              report.frame.offset.x(), report.frame.offset.y(), report.frame.offset.z());
  if (report.mode == "gps") {
    PrintStatsTable("GPS residuals of inlier cameras", report.camera_stats, report.gsd_m);
  } else {
    PrintPoints(report.control_points, "control");
    PrintPoints(report.check_points, "check");
    if (report.check_stats.count > 0) PrintStatsTable("Check points", report.check_stats, report.gsd_m);
    PrintStatsTable("Control points", report.control_stats, report.gsd_m);
  }
  std::printf("wrote %s (model, offset.txt, residuals.csv, accuracy.csv, report.json, %zu plots)\n",
              o.output_dir.c_str(), plots.size());
  return 0;
}

RegisterCommand reg({"georef", "Geo-reference a model with GCPs (gcp_list.txt) or image GPS", [](CLI::App& app) {
  auto o = std::make_shared<GeorefCommandOptions>();
  app.add_option("--model", o->model_dir, "Input sparse model folder (COLMAP text or binary)")->required();
  app.add_option("--gcps", o->gcp_path, "GCP file in OpenDroneMap gcp_list.txt format (first line: CRS); none: GPS mode with --database");
  app.add_option("--control", o->control_path,
                 "File with the names of the control points, one per line; the other GCPs are check points "
                 "(none: all GCPs control, no check points)");
  app.add_option("--database", o->database_path, "Workspace database with the images' EXIF GPS (GPS mode); none: --gcps is required");
  app.add_option("--output", o->output_dir, "Output folder: geo-referenced model, offset.txt, residuals, report, plots")
      ->required();
  AddFieldFlags(app, &o->georef, GeoreferenceFieldFlags());
  app.add_flag("--no-ba", [o](int64_t) { o->georef.run_ba = false; o->georef.gps_priors_in_ba = false; },
               "Similarity only, no absolute bundle adjustment");
  AddThreadsOption(app, &o->georef.ba.num_threads, "Ceres threads of the absolute BA");
  app.add_flag("--text", o->text, "Write the model as COLMAP text files instead of binary");
  return [o]() { return RunGeoref(*o); };
}, FieldFlagNames<GeoreferenceOptions>(GeoreferenceFieldFlags())});

}  // namespace
}  // namespace psfm::cli
