#include "tools/georef_plot.h"

#include <filesystem>

#include "tools/svg_plot.h"

namespace psfm::cli {
namespace {

// The points plotted along x: check points first, then control points (GCP mode) or every
// GPS image (GPS mode); only valid residuals.
std::vector<const PointResidual*> PlottedPoints(const GeoreferenceReport& report) {
  std::vector<const PointResidual*> out;
  for (const auto* list : {&report.check_points, &report.control_points, &report.cameras}) {
    for (const auto& r : *list) {
      if (r.valid) out.push_back(&r);
    }
  }
  return out;
}

plot::Chart AxisChart(const GeoreferenceReport& report, const std::vector<const PointResidual*>& points, int axis) {
  static const char* kAxis[3] = {"X", "Y", "Z"};
  const bool gps = report.mode == "gps";
  plot::Chart chart;
  chart.title = std::string(gps ? "GPS residuals, " : "GCP residuals, ") + kAxis[axis];
  chart.y_label = std::string(kAxis[axis]) + " residual (m)";
  chart.x_label = gps ? "image index" : "point";
  chart.group_bars = false;  // one bar per point, coloured by its role
  plot::Series first{gps ? "GPS inlier" : "check point", gps ? plot::SeriesStyle::kScatter : plot::SeriesStyle::kBar,
                     {}, {}, "#1f77b4"};
  plot::Series second{gps ? "GPS outlier" : "control point",
                      gps ? plot::SeriesStyle::kScatter : plot::SeriesStyle::kBar, {}, {}, "#ff7f0e"};
  for (size_t i = 0; i < points.size(); ++i) {
    const PointResidual& r = *points[i];
    if (!gps) chart.categories.push_back(r.name);
    const bool primary = gps ? r.control : !r.control;
    plot::Series& s = primary ? first : second;
    s.x.push_back(static_cast<double>(i));
    s.y.push_back(r.residual_m[axis]);
  }
  for (auto* s : {&first, &second}) {
    if (!s->y.empty()) chart.series.push_back(*s);
  }
  if (report.gsd_m > 0) {
    chart.reference_lines = {{report.gsd_m, "+1 GSD"}, {-report.gsd_m, "-1 GSD"}};
  }
  return chart;
}

plot::Chart GroupedChart(const GeoreferenceReport& report, const std::vector<const PointResidual*>& points) {
  plot::Chart chart;
  chart.title = report.mode == "gps" ? "GPS residuals per image" : "GCP residuals per point";
  chart.y_label = "residual (m)";
  chart.x_label = report.mode == "gps" ? "image index" : "point";
  const plot::SeriesStyle style = report.mode == "gps" ? plot::SeriesStyle::kLine : plot::SeriesStyle::kBar;
  for (int axis = 0; axis < 3; ++axis) {
    plot::Series s{std::string(1, "XYZ"[axis]), style, {}, {}, ""};
    for (const auto* r : points) s.y.push_back(r->residual_m[axis]);
    chart.series.push_back(s);
  }
  if (report.mode != "gps") {
    for (const auto* r : points) chart.categories.push_back(r->name + (r->control ? " (c)" : ""));
  }
  return chart;
}

}  // namespace

std::vector<std::string> WriteGeoreferencePlots(const GeoreferenceReport& report, const std::string& dir) {
  const std::vector<const PointResidual*> points = PlottedPoints(report);
  std::vector<std::string> written;
  if (points.empty()) return written;
  const std::filesystem::path root(dir);
  for (int axis = 0; axis < 3; ++axis) {
    const std::string path = (root / (std::string("residuals_") + "xyz"[axis] + ".svg")).string();
    plot::WriteSvg(AxisChart(report, points, axis), path);
    written.push_back(path);
  }
  const std::string path = (root / "residuals_xyz.svg").string();
  plot::WriteSvg(GroupedChart(report, points), path);
  written.push_back(path);
  return written;
}

}  // namespace psfm::cli
