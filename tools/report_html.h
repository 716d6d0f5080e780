// The human-readable quality report of a `psfm reconstruct` output folder: report.html, one
// self-contained file (inline SVG, no scripts, no network) with
//   - dataset summary (images, cameras, image size, registered images, points, track length,
//     reprojection error, total time);
//   - time and peak memory per stage;
//   - the match graph drawn at the camera positions, edges shaded by weight, with the WCDS
//     vertices highlighted (paper Fig. 9) and the clusters coloured (paper Fig. 11);
//   - a top view of the sparse cloud with the cameras, and the images that failed with reasons;
//   - the reprojection-error histogram and per-image observations / error;
//   - check-point residuals per axis when GCPs were used (paper Fig. 15).
// Drawing code lives in tools/ (with svg_plot.h), never in the engine libraries.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "scene/scene.h"

namespace psfm::report {

// Everything the report shows, loaded from an output folder (or built by hand in tests).
struct ReportInputs {
  std::string title = "psfm reconstruction report";
  Reconstruction model;                 // final model (may be empty)
  nlohmann::json run;                   // report.json (may be empty)
  nlohmann::json match_graph;           // match_graph.json (may be empty)
  std::vector<image_t> wcds_images;     // WCDS vertex set
  std::vector<std::vector<image_t>> clusters;
  // Image positions for drawing when an image is not in the model (e.g. from GPS), x/y metres.
  std::map<image_t, Eigen::Vector2d> fallback_positions;
};

// Reads report.json, match_graph.json, wcds.json, clusters.json and the model in
// <dir>/sparse (COLMAP format) where present. Missing pieces leave their section with a note;
// a malformed JSON file throws InputError naming it.
ReportInputs LoadReportInputs(const std::string& output_dir);

// The HTML document.
std::string RenderReportHtml(const ReportInputs& inputs);

// How every report.html psfm writes begins (by which `psfm report` recognises its own file).
inline constexpr const char* kReportHtmlPrefix =
    "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><meta name=\"generator\" content=\"psfm\">";

// True if `path` is a report.html written by psfm (this version or an older one).
bool IsReportHtml(const std::filesystem::path& path);

// Writes <output_dir>/report.html atomically (temp file + rename); returns its path.
std::string WriteReportHtml(const std::string& output_dir, const ReportInputs& inputs);

// Section titles, in the order RenderReportHtml emits them (the screenshot check uses them).
std::vector<std::string> ReportSectionTitles();

}  // namespace psfm::report
