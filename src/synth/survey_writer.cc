// WriteSurvey (synth/survey.h): renders the planned survey and writes its directory.
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/check.h"
#include "core/thread_pool.h"
#include "core/timer.h"
#include "features/exif.h"
#include "scene/colmap_io.h"
#include "synth/overlap.h"
#include "synth/survey.h"

namespace psfm {
namespace {

namespace fs = std::filesystem;

constexpr double kSensorPixelsPerMm = 1000.0 / 4.4;  // simulated 4.4 um pixel pitch (EXIF focal)

std::ofstream OpenOut(const fs::path& path) {
  std::ofstream out(path);
  if (!out) throw InputError("cannot write " + path.string());
  return out;
}

void CloseOut(std::ofstream* out, const fs::path& path) {
  out->close();
  if (!*out) throw InputError("error writing " + path.string());
}

void WriteCamerasTxt(const Camera& camera, const fs::path& path) {
  std::string model;
  std::vector<double> params;
  CameraToColmap(camera, &model, &params);
  std::ofstream out = OpenOut(path);
  out << "# Camera list with one line of data per camera:\n"
      << "#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n# Number of cameras: 1\n";
  char buf[64];
  out << camera.camera_id << " " << model << " " << camera.width << " " << camera.height;
  for (double p : params) {
    std::snprintf(buf, sizeof(buf), " %.17g", p);
    out << buf;
  }
  out << "\n";
  CloseOut(&out, path);
}

// gcp_list.txt with more digits than WriteGcpList (exact pixel positions to 1e-9 px).
void WriteGcpListTxt(const GcpList& gcps, const fs::path& path) {
  std::ofstream out = OpenOut(path);
  out << gcps.crs << "\n";
  char buf[512];
  for (const auto& p : gcps.points)
    for (const auto& o : p.observations) {
      std::snprintf(buf, sizeof(buf), "%.8f %.8f %.8f %.9f %.9f %s %s\n", p.xyz.x(), p.xyz.y(), p.xyz.z(), o.xy.x(),
                    o.xy.y(), o.image_name.c_str(), p.name.c_str());
      out << buf;
    }
  CloseOut(&out, path);
}

void WriteLines(const std::vector<std::string>& lines, const fs::path& path) {
  std::ofstream out = OpenOut(path);
  for (const auto& l : lines) out << l << "\n";
  CloseOut(&out, path);
}

void WriteGpsTxt(const Survey& s, const fs::path& path) {
  std::ofstream out = OpenOut(path);
  out << "# Simulated GPS (also in the JPEG EXIF): NAME LATITUDE_DEG LONGITUDE_DEG ALTITUDE_M (WGS84)\n";
  char buf[256];
  for (size_t k = 0; k < s.plan.images.size(); ++k) {
    const auto& g = s.gps_lat_lon_alt[k];
    std::snprintf(buf, sizeof(buf), "%s %.10f %.10f %.4f\n", s.plan.images[k].name.c_str(), g[0], g[1], g[2]);
    out << buf;
  }
  CloseOut(&out, path);
}

// The truth for pair selection: every pair sharing >= kMinListedOverlap of its footprint.
constexpr double kMinListedOverlap = 0.1;

void WriteOverlapPairsTxt(const Survey& s, const TerrainRenderer& renderer, int num_threads, const fs::path& path) {
  std::ofstream out = OpenOut(path);
  out << "# Truly overlapping image pairs: NAME1 NAME2 OVERLAP, the mean two-way share of one image's\n"
         "# footprint that the other sees (ray-cast on the rendered scene, occlusion-aware), >= 0.1\n";
  char buf[64];
  for (const OverlapPair& p : OverlappingPairs(s, renderer, kMinListedOverlap, num_threads)) {
    std::snprintf(buf, sizeof(buf), " %.3f\n", p.overlap);
    out << s.plan.images[p.i].name << " " << s.plan.images[p.j].name << buf;
  }
  CloseOut(&out, path);
}

void WriteOffsetTxt(const std::string& crs, const Eigen::Vector3d& offset, const fs::path& path) {
  std::ofstream out = OpenOut(path);
  char buf[128];
  std::snprintf(buf, sizeof(buf), "%.6f %.6f %.6f\n", offset.x(), offset.y(), offset.z());
  out << "# geo = local + offset, in the CRS of the first line\n" << crs << "\n" << buf;
  CloseOut(&out, path);
}

void WriteImage(const RgbImage& image, const SurveyOptions& o, const fs::path& path) {
  cv::Mat rgb(image.height, image.width, CV_8UC3, const_cast<uint8_t*>(image.data.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  std::vector<int> params;
  if (o.image_format == "jpg") params = {cv::IMWRITE_JPEG_QUALITY, o.jpeg_quality};
  else params = {cv::IMWRITE_PNG_COMPRESSION, 3};
  if (!cv::imwrite(path.string(), bgr, params)) throw InputError("cannot write image " + path.string());
}

void CheckOutputDir(const fs::path& dir, bool overwrite) {
  std::error_code ec;
  if (!fs::exists(dir, ec)) return;
  if (!fs::is_directory(dir, ec)) throw InputError("output " + dir.string() + " exists and is not a directory");
  if (!fs::is_empty(dir, ec) && !overwrite)
    throw InputError("output directory " + dir.string() + " is not empty (use --overwrite to replace it)");
}

}  // namespace

SurveyReport WriteSurvey(const SurveyOptions& options, const std::string& output_dir, bool overwrite,
                         const ProgressCallback& progress) {
  Timer total;
  options.Check();
  if (output_dir.empty()) throw InputError("survey output directory is empty");
  const fs::path out_dir = fs::absolute(fs::path(output_dir)).lexically_normal();
  CheckOutputDir(out_dir, overwrite);
  const fs::path tmp = out_dir.parent_path() / (out_dir.filename().string() + ".tmp-" + std::to_string(getpid()));
  std::error_code ec;
  fs::remove_all(tmp, ec);
  if (!fs::create_directories(tmp / "images", ec) || !fs::create_directories(tmp / "ground_truth", ec))
    throw InputError("cannot create " + tmp.string());

  SurveyReport report;
  try {
    Timer timer;
    ReportProgress(progress, "synth: bake scene", 0, 1);
    Survey survey;
    std::unique_ptr<TerrainRenderer> renderer;
    PlanSurvey(options, &survey, &renderer);
    ReportProgress(progress, "synth: bake scene", 1, 1);
    report.bake_seconds = timer.ElapsedSeconds();

    timer.Restart();
    const size_t n = survey.plan.images.size();
    std::atomic<size_t> done{0};
    ReportProgress(progress, "synth: render images", 0, n);
    ParallelFor(0, n, options.num_threads, [&](size_t k) {
      const PlannedImage& im = survey.plan.images[k];
      const RgbImage image = renderer->Render(survey.camera, im.cam_from_world, k, 1);
      WriteImage(image, options, tmp / "images" / im.name);
      ReportProgress(progress, "synth: render images", ++done, n);
    });
    if (options.image_format == "jpg" && options.write_exif_gps) {
      for (size_t k = 0; k < n; ++k) {
        ImageExif exif;
        exif.gps = survey.gps_lat_lon_alt[k];
        exif.focal_length_mm = options.exif_focal_scale * survey.camera.fx() / kSensorPixelsPerMm;
        exif.focal_plane_px_per_mm = kSensorPixelsPerMm;
        exif.focal_plane_reference_width_px = survey.camera.width;
        const fs::path path = tmp / "images" / survey.plan.images[k].name;
        if (!WriteImageExif(path.string(), exif)) throw InputError("cannot write EXIF into " + path.string());
      }
    }
    report.render_seconds = timer.ElapsedSeconds();

    WriteCamerasTxt(survey.camera, tmp / "cameras.txt");
    WriteGcpListTxt(survey.gcps, tmp / "gcp_list.txt");
    WriteLines(survey.control, tmp / "control.txt");
    WriteColmapModel(survey.ground_truth, (tmp / "ground_truth").string(), ColmapFormat::kText);
    WriteGpsTxt(survey, tmp / "ground_truth" / "gps.txt");
    WriteOffsetTxt(options.geo_crs, options.geo_offset, tmp / "ground_truth" / "offset.txt");
    WriteOverlapPairsTxt(survey, *renderer, options.num_threads, tmp / "ground_truth" / "overlap_pairs.txt");
    {  // The GSD for `psfm compare` (same file name and key as `psfm synth-block`).
      std::ofstream meta(tmp / "ground_truth" / "synth_block.json");
      meta.precision(17);
      meta << "{\"gsd_m\": " << survey.gsd_m << "}\n";
    }

    report.num_images = static_cast<int>(n);
    report.num_gcps = static_cast<int>(survey.gcps.points.size());
    for (const auto& p : survey.gcps.points) report.num_gcp_observations += static_cast<int>(p.observations.size());
    report.gsd_m = survey.gsd_m;
    report.texel_m = renderer->texel_m();
    const auto& t = survey.terrain.options;
    report.terrain_extent_m = Eigen::Vector4d(t.min_x_m, t.min_y_m, t.max_x_m, t.max_y_m);
  } catch (...) {
    fs::remove_all(tmp, ec);
    throw;
  }
  if (fs::exists(out_dir, ec)) fs::remove_all(out_dir, ec);
  fs::rename(tmp, out_dir, ec);
  if (ec) throw InputError("cannot rename " + tmp.string() + " to " + out_dir.string() + ": " + ec.message());
  report.output_dir = out_dir.string();
  report.success = true;
  report.total_seconds = total.ElapsedSeconds();
  return report;
}

}  // namespace psfm
