// `psfm map`: incremental reconstruction from a workspace database (COLMAP schema) alone.
// Writes DIR/<k>/ (COLMAP binary + text model, points.ply) for every model and DIR/stats.json;
// everything is written into a hidden temporary folder next to DIR and renamed to DIR at the end,
// so a failure leaves earlier output intact. DIR must be new, empty or an earlier `psfm map`
// output (tools/output_guard.h); it is checked, like every input, before the reconstruction.
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <set>
#include <string>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "core/check.h"
#include "core/timer.h"
#include "features/database.h"
#include "mapper/incremental_mapper.h"
#include "parallel/fields_json.h"
#include "scene/colmap_io.h"
#include "scene/mapper_input.h"
#include "scene/ply.h"
#include "tools/command.h"
#include "tools/field_flags.h"
#include "tools/output_guard.h"

namespace psfm::cli {
namespace {

namespace fs = std::filesystem;

struct MapCommandOptions {
  std::string database_path;
  std::string output_dir;
  std::string image_list_path;  // optional: one image name per line
  std::string image_dir;        // optional: colours the points
  IncrementalMapperOptions mapper;
};

// Image ids of the names listed in the file (blank lines and '#' comments skipped).
std::vector<image_t> ReadImageList(const std::string& path, const Database& database) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open the image list");
  std::map<std::string, image_t> ids;
  for (const ImageRecord& r : database.ReadAllImages()) ids[r.name] = r.image_id;
  std::vector<image_t> out;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    auto it = ids.find(line);
    if (it == ids.end()) throw InputError(path + ":" + std::to_string(n) + ": image '" + line + "' is not in the database");
    out.push_back(it->second);
  }
  if (out.empty()) throw InputError(path + ": the image list is empty");
  return out;
}

// Mean colour of every point over its observations in the images found under image_dir.
void ColorPoints(const std::string& image_dir, Reconstruction* model) {
  std::unordered_map<point3D_t, Eigen::Vector3d> sum;
  std::unordered_map<point3D_t, int> count;
  for (const auto& [id, image] : model->images) {
    const cv::Mat bgr = cv::imread((fs::path(image_dir) / image.name).string(), cv::IMREAD_COLOR);
    if (bgr.empty()) {
      Warn("cannot read " + (fs::path(image_dir) / image.name).string() + " for point colours");
      continue;
    }
    for (const Point2D& p : image.points2D) {
      if (!p.HasPoint3D()) continue;
      const int x = static_cast<int>(std::lround(p.xy.x())), y = static_cast<int>(std::lround(p.xy.y()));
      if (x < 0 || y < 0 || x >= bgr.cols || y >= bgr.rows) continue;
      const cv::Vec3b c = bgr.at<cv::Vec3b>(y, x);
      auto& s = sum[p.point3D_id];
      s += Eigen::Vector3d(c[2], c[1], c[0]);
      ++count[p.point3D_id];
    }
  }
  for (auto& [id, point] : model->points3D) {
    auto it = count.find(id);
    if (it == count.end()) continue;
    point.color = (sum[id] / it->second).array().round().cast<uint8_t>();
  }
}

nlohmann::json StatsJson(const MapperResult& result, size_t num_input_images, double load_s) {
  nlohmann::json j;
  j["num_input_images"] = num_input_images;
  j["num_models"] = result.models.size();
  size_t registered = 0;
  for (const Reconstruction& m : result.models) registered += m.images.size();
  j["num_registered_images"] = registered;
  for (const Reconstruction& m : result.models) {
    Reconstruction copy = m;
    nlohmann::json mj;
    mj["num_registered_images"] = m.images.size();
    mj["num_points3D"] = m.points3D.size();
    mj["num_observations"] = NumObservations(m);
    mj["mean_track_length"] = MeanTrackLength(m);
    mj["mean_reprojection_error_px"] = UpdateReprojectionErrors(&copy);
    j["models"].push_back(mj);
  }
  const nlohmann::json stats = ReportToJson(result.stats);  // MapperStats' keys
  for (const auto& [key, value] : stats.items()) j[key] = value;
  j["time_s"]["load"] = load_s;
  nlohmann::json un = nlohmann::json::object();
  for (const auto& [id, reason] : result.unregistered) un[std::to_string(id)] = reason;
  j["unregistered"] = un;
  return j;
}

// Writes every model and stats.json into `dir` (created).
void WriteOutputs(const MapCommandOptions& o, MapperResult* result, const nlohmann::json& stats, const fs::path& dir) {
  fs::create_directories(dir);
  for (size_t k = 0; k < result->models.size(); ++k) {
    Reconstruction& model = result->models[k];
    if (!o.image_dir.empty()) ColorPoints(o.image_dir, &model);
    const fs::path model_dir = dir / std::to_string(k);
    fs::create_directories(model_dir / "text");
    WriteColmapModel(model, model_dir.string(), ColmapFormat::kBinary);
    WriteColmapModel(model, (model_dir / "text").string(), ColmapFormat::kText);
    WritePly(model, (model_dir / "points.ply").string());
  }
  std::ofstream out(dir / "stats.json");
  out << stats.dump(2) << "\n";
  out.close();
  if (!out) throw InputError((dir / "stats.json").string() + ": write failed");
}

const OutputFolderKind kMapOutput{"map", {"#", "stats.json"}, {"stats.json"}, /*replaced_whole=*/true};

std::vector<std::string> Inputs(const MapCommandOptions& o) { return {o.database_path, o.image_list_path, o.image_dir}; }

int RunMap(const MapCommandOptions& o) {
  o.mapper.Check();
  RequireInputFile("--database", o.database_path);
  if (!o.image_list_path.empty()) RequireInputFile("--image-list", o.image_list_path);
  if (!o.image_dir.empty()) RequireInputFolder("--images", o.image_dir);
  CheckOutputFolder("--output", o.output_dir, kMapOutput, Inputs(o));
  Timer load_timer;
  const Database database(o.database_path, DatabaseMode::kReadOnly);
  database.QuickCheck();
  std::vector<image_t> ids;
  if (!o.image_list_path.empty()) ids = ReadImageList(o.image_list_path, database);
  const MapperInput input = LoadMapperInput(database, ids, o.mapper.min_num_matches);
  const double load_s = load_timer.ElapsedSeconds();
  Info("map: " + std::to_string(input.images.size()) + " images, " + std::to_string(input.pairs.size()) +
       " verified pairs loaded in " + std::to_string(load_s) + " s");
  if (input.images.empty()) throw InputError(o.database_path + ": no images to reconstruct");
  if (input.pairs.empty()) {
    std::cerr << "psfm map: error: too few matches: no image pair of " << o.database_path << " has "
              << o.mapper.min_num_matches << " or more verified matches\n";
    return 1;
  }
  MapperResult result = RunIncrementalMapper(input, o.mapper, MakeProgress());
  if (result.models.empty()) {
    std::cerr << "psfm map: error: no model could be reconstructed (no initial pair with "
              << o.mapper.init_min_num_inliers << " inliers and " << o.mapper.init_min_tri_angle_deg
              << " deg triangulation angle); output left unchanged\n";
    return 1;
  }
  const nlohmann::json stats = StatsJson(result, input.images.size(), load_s);
  const fs::path final_dir = fs::absolute(o.output_dir).lexically_normal();
  const fs::path partial = TemporarySibling(final_dir.string());  // new: ours to remove
  try {
    WriteOutputs(o, &result, stats, partial);
    MarkOutputFolder(partial.string(), kMapOutput);
    ReplaceOutputFolder(partial.string(), final_dir.string(), kMapOutput, Inputs(o));
  } catch (...) {
    std::error_code ec;
    fs::remove_all(partial, ec);
    throw;
  }
  for (size_t k = 0; k < result.models.size(); ++k)
    Info("map: model " + std::to_string(k) + ": " + std::to_string(result.models[k].images.size()) + " images, " +
         std::to_string(result.models[k].points3D.size()) + " points");
  Info("map: " + std::to_string(result.unregistered.size()) + " images unregistered (reasons in stats.json); " +
       "total " + std::to_string(result.stats.time_total_s) + " s -> " + final_dir.string());
  return 0;
}

// The mapper options `map` exposes: one entry per flag (binding, help and the flag in Check()
// errors all come from here; tools/field_flags.h).
const std::vector<FieldFlag>& MapperFieldFlags() {
  static const std::vector<FieldFlag> table = {
      {"seed", "--seed", "Seed of every RANSAC stream"},
      {"min_num_matches", "--min-num-matches", "Ignore pairs with fewer verified matches"},
      {"init_min_num_inliers", "--init-min-num-inliers", "Initial pair: minimum relative-pose inliers"},
      {"init_min_tri_angle_deg", "--init-min-tri-angle", "Initial pair: minimum median triangulation angle, degrees"},
      {"abs_pose_max_error_px", "--abs-pose-max-error", "Registration RANSAC threshold, pixels"},
      {"abs_pose_min_num_inliers", "--abs-pose-min-num-inliers", "Registration: minimum inliers"},
      {"global_ba_growth", "--global-ba-growth", "Global BA each time the model grows by this fraction"},
      {"global_ba_min_interval", "--global-ba-min-interval",
       "Global BA only after at least this many new images too (0: no minimum)"},
      {"intermediate_ba_max_iterations", "--intermediate-ba-max-iterations",
       "Iteration cap of the global BAs while a model grows (its last two BAs: 50)"},
      {"intermediate_ba_function_tolerance", "--intermediate-ba-function-tolerance",
       "Relative cost change that stops the global BAs while a model grows (its last two BAs: 1e-6; "
       "1e-6 here: the schedule before session 10)"},
      {"local_ba_num_images", "--local-ba-images", "Images in the local BA window"},
      {"local_ba_function_tolerance", "--local-ba-function-tolerance",
       "Relative cost change that stops a local BA (1e-6: the schedule before session 10)"},
      {"self_calibration.enabled", "--refine-intrinsics",
       "Self-calibrate: refine focal, k1, k2 in global BAs within bounds (see psfm reconstruct --intrinsics); "
       "fixed by default"},
  };
  return table;
}

const RegisterCommand kRegisterMap({"map", "Incremental reconstruction from a workspace database", [](CLI::App& app) {
  auto o = std::make_shared<MapCommandOptions>();
  app.add_option("--database", o->database_path, "Workspace database (COLMAP schema)")->required();
  app.add_option("--output", o->output_dir, "Output folder: <k>/ per model (COLMAP binary, text/, points.ply), stats.json")
      ->required();
  app.add_option("--image-list", o->image_list_path, "Reconstruct only the images named in this file (one per line); none: all images");
  app.add_option("--images", o->image_dir, "Image folder, only used to colour the points; none: grey points");
  AddThreadsOption(app, &o->mapper.num_threads, "bundle adjustment");
  AddFieldFlags(app, &o->mapper, MapperFieldFlags());
  auto single = std::make_shared<bool>(false);
  app.add_flag("--single-model", *single, "Stop after the first model instead of reconstructing every component");
  return [o, single]() {
    o->mapper.multiple_models = !*single;
    return RunMap(*o);
  };
}, FieldFlagNames<IncrementalMapperOptions>(MapperFieldFlags())});

}  // namespace
}  // namespace psfm::cli
