// `psfm compare`: aligns a reconstructed COLMAP model to a ground-truth model (robust similarity
// on camera centres, images matched by name) and reports registered images, camera-centre error
// (median / RMSE in metres and GSD), rotation error and mean reprojection error. Prints a
// summary and writes the figures as JSON. See synth/model_compare.h. Without --ground-truth
// (a real image set) it reports the model's own statistics only.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "core/check.h"
#include "parallel/run_report.h"
#include "scene/colmap_io.h"
#include "synth/model_compare.h"
#include "tools/command.h"
#include "tools/field_flags.h"
#include "tools/option_flags.h"
#include "tools/output_guard.h"

namespace psfm::cli {
namespace {

namespace fs = std::filesystem;

struct CompareCommandOptions {
  std::string model_dir;
  std::string ground_truth_dir;
  std::string output_path;  // default: <model>/comparison.json
  double gsd_m = 0;         // 0: read from <ground-truth>/synth_block.json
  ModelCompareOptions compare;
};

double ResolveGsd(const CompareCommandOptions& o) {
  if (o.gsd_m > 0) return o.gsd_m;
  const fs::path meta = fs::path(o.ground_truth_dir) / "synth_block.json";
  std::ifstream in(meta);
  if (!in) throw InputError("--gsd not given and " + meta.string() + " not found");
  try {
    return nlohmann::json::parse(in).at("gsd_m").get<double>();
  } catch (const nlohmann::json::exception& e) {
    throw InputError(meta.string() + ": no gsd_m (" + e.what() + ")");
  }
}

// The JSON file to write, checked before any work: new, or an earlier output of psfm compare.
std::string CheckedOutput(const CompareCommandOptions& o, const char* default_name) {
  RequireInputFolder("--model", o.model_dir);
  if (!o.ground_truth_dir.empty()) RequireInputFolder("--ground-truth", o.ground_truth_dir);
  const std::string out = o.output_path.empty() ? (fs::path(o.model_dir) / default_name).string() : o.output_path;
  std::vector<std::string> inputs;  // the files of both models
  for (const std::string& d : {o.model_dir, o.ground_truth_dir}) {
    if (d.empty()) continue;
    for (const char* f : {"cameras.bin", "images.bin", "points3D.bin", "cameras.txt", "images.txt", "points3D.txt",
                          "synth_block.json"})
      inputs.push_back((fs::path(d) / f).string());
  }
  CheckOutputFile(o.output_path.empty() ? "--model" : "--output", out, "compare",
                  [](const fs::path& p) { return IsJsonObjectWithKey(p, "mean_reprojection_error_px"); }, inputs);
  return out;
}

// Registered images, points, observations, track length and reprojection error of a model.
int RunModelStatistics(const CompareCommandOptions& o) {
  const std::string out = CheckedOutput(o, "statistics.json");
  Reconstruction estimate = ReadColmapModel(o.model_dir);
  const double error = UpdateReprojectionErrors(&estimate);
  const nlohmann::json j = {{"num_images", estimate.images.size()},
                            {"num_registered", NumRegisteredImages(estimate)},
                            {"num_points3D", estimate.points3D.size()},
                            {"num_observations", NumObservations(estimate)},
                            {"mean_track_length", MeanTrackLength(estimate)},
                            {"mean_reprojection_error_px", error}};
  WriteTextAtomically(out, j.dump(2) + "\n");
  std::printf("compare: %zu / %zu images registered, %zu points, mean track length %.2f, mean reprojection "
              "error %.3f px (no ground truth); JSON in %s\n",
              NumRegisteredImages(estimate), estimate.images.size(), estimate.points3D.size(), MeanTrackLength(estimate),
              error, out.c_str());
  return 0;
}

int Run(const CompareCommandOptions& o) {
  o.compare.Check();
  if (o.ground_truth_dir.empty()) return RunModelStatistics(o);
  const std::string out = CheckedOutput(o, "comparison.json");
  const double gsd = ResolveGsd(o);
  const Reconstruction estimate = ReadColmapModel(o.model_dir);
  const Reconstruction truth = ReadColmapModel(o.ground_truth_dir);
  const ModelComparison c = CompareToGroundTruth(estimate, truth, gsd, o.compare);
  std::ostringstream json;
  json << ModelComparisonToJson(c) << "\n";
  WriteTextAtomically(out, json.str());
  std::printf("compare: %zu / %zu images registered (%.1f%%), %zu alignment inliers%s\n", c.num_registered,
              c.num_ground_truth_images, 100 * c.registered_ratio, c.num_alignment_inliers,
              c.success ? "" : " -- alignment FAILED");
  if (c.success) {
    std::printf("compare: camera centre error median %.4f m (%.2f GSD), RMSE %.4f m (%.2f GSD), max %.4f m\n",
                c.center_error_median_m, c.center_error_median_gsd, c.center_error_rmse_m, c.center_error_rmse_gsd,
                c.center_error_max_m);
    std::printf("compare: rotation error median %.4f deg, max %.4f deg\n", c.rotation_error_median_deg,
                c.rotation_error_max_deg);
  }
  std::printf("compare: %zu points, mean track length %.2f, mean reprojection error %.3f px; JSON in %s\n",
              c.num_points3D, c.mean_track_length, c.mean_reprojection_error_px, out.c_str());
  return c.success ? 0 : 1;
}

const RegisterCommand kRegisterCompare(
    {"compare", "Compare a reconstruction with a ground-truth model", [](CLI::App& app) {
       auto o = std::make_shared<CompareCommandOptions>();
       app.add_option("--model", o->model_dir, "Reconstructed COLMAP model folder (.bin or .txt)")->required();
       app.add_option("--ground-truth", o->ground_truth_dir,
                      "Ground-truth COLMAP model folder; none: the model's own statistics only");
       app.add_option("--gsd", o->gsd_m,
                      "Ground sampling distance of the ground truth (m/pixel); 0: from <ground-truth>/synth_block.json");
       app.add_option("--output", o->output_path,
                      "JSON output file; none: <model>/comparison.json, or <model>/statistics.json without ground truth");
       AddFieldFlags(app, &o->compare, CompareFieldFlags());
       return [o]() { return Run(*o); };
     },
     JoinFlagNames({FieldFlagNames<ModelCompareOptions>(CompareFieldFlags()), {{"CompareToGroundTruth: gsd_m", "--gsd"}}})});

}  // namespace
}  // namespace psfm::cli
