// Small SVG chart writer for the CLI's reports (drawing code stays out of the engine
// libraries). One chart = axes with "nice" ticks, axis labels, a title, a legend and any mix of
// line, scatter and bar series; bar series are grouped side by side per category. Output is
// plain SVG 1.1 text (no scripts, no external fonts), viewable in any browser.
//
//   plot::Chart chart;
//   chart.title = "Check-point residuals, X";  chart.y_label = "residual (m)";
//   chart.categories = {"gcp_1", "gcp_2"};
//   chart.series.push_back({"X", plot::SeriesStyle::kBar, {}, {0.01, -0.02}});
//   plot::WriteSvg(chart, "residuals_x.svg");
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace psfm::plot {

enum class SeriesStyle { kLine, kScatter, kBar };

struct Series {
  std::string label;                    // legend text; empty: not in the legend
  SeriesStyle style = SeriesStyle::kLine;
  std::vector<double> x;                // data x; empty: 0, 1, 2, ... (category index)
  std::vector<double> y;                // data y (same length as x when x is given)
  std::string color;                    // CSS colour; empty: the palette colour of the series index
};

// A horizontal reference line (e.g. +-1 GSD) drawn dashed across the plot.
struct ReferenceLine {
  double y = 0;
  std::string label;
};

struct Chart {
  std::string title;
  std::string x_label;
  std::string y_label;
  std::vector<std::string> categories;  // x tick labels at 0, 1, 2, ... (bar charts); empty: numeric x ticks
  std::vector<Series> series;
  std::vector<ReferenceLine> reference_lines;
  bool group_bars = true;               // bar series side by side per x; false: full-width bars at their x
  std::optional<double> y_min, y_max;   // axis range; default: data range with 5% margin (bars include 0)
  int width_px = 720;                   // SVG canvas size, pixels
  int height_px = 420;
  void Check() const;                   // throws psfm::InputError naming the bad field
};

// About target_count round tick values (1, 2, 5 x 10^k steps) covering [lo, hi].
std::vector<double> NiceTicks(double lo, double hi, int target_count = 6);
// The SVG document text.
std::string RenderSvg(const Chart& chart);
// Writes RenderSvg(chart) to path; InputError when the file cannot be written.
void WriteSvg(const Chart& chart, const std::string& path);

}  // namespace psfm::plot
