#include "tools/svg_plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>

#include "core/check.h"
#include "core/xml_escape.h"

namespace psfm::plot {
namespace {

const char* const kPalette[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#17becf"};
constexpr int kPaletteSize = 7;
constexpr double kLeft = 72, kRight = 24, kTop = 44, kBottom = 64;  // margins, pixels

std::string Escape(const std::string& s) { return EscapeXml(s); }

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.2f", v);
  return buf;
}

std::string TickLabel(double v, double step) {
  const int decimals = std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.*f", std::min(decimals, 10), std::abs(v) < 1e-12 * step ? 0.0 : v);
  return buf;
}

double XOf(const Series& s, size_t i) { return s.x.empty() ? static_cast<double>(i) : s.x[i]; }

std::string ColorOf(const Series& s, size_t index) {
  return s.color.empty() ? kPalette[index % kPaletteSize] : s.color;
}

struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void Add(double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  bool Valid() const { return lo <= hi; }
};

// Data-to-pixel mapping of the plot area.
struct Frame {
  double x0, x1, y0, y1;                   // data range
  double left, right, top, bottom;         // pixel box
  double Px(double x) const { return left + (x - x0) / (x1 - x0) * (right - left); }
  double Py(double y) const { return bottom - (y - y0) / (y1 - y0) * (bottom - top); }
};

Frame MakeFrame(const Chart& chart) {
  Range xr, yr;
  bool has_bars = false;
  for (const auto& s : chart.series) {
    for (size_t i = 0; i < s.y.size(); ++i) {
      xr.Add(XOf(s, i));
      yr.Add(s.y[i]);
    }
    has_bars = has_bars || s.style == SeriesStyle::kBar;
  }
  for (const auto& r : chart.reference_lines) yr.Add(r.y);
  if (has_bars) yr.Add(0.0);
  if (!chart.categories.empty()) {
    xr.Add(-0.5);
    xr.Add(static_cast<double>(chart.categories.size()) - 0.5);
  } else if (has_bars && xr.Valid()) {
    xr.Add(xr.lo - 0.5);
    xr.Add(xr.hi + 0.5);
  }
  if (!xr.Valid()) xr = {0, 1};
  if (!yr.Valid()) yr = {0, 1};
  if (xr.hi - xr.lo <= 0) xr = {xr.lo - 0.5, xr.hi + 0.5};
  if (yr.hi - yr.lo <= 0) yr = {yr.lo - 1, yr.hi + 1};
  const double margin = 0.05 * (yr.hi - yr.lo);
  Frame f;
  f.x0 = xr.lo;
  f.x1 = xr.hi;
  f.y0 = chart.y_min ? *chart.y_min : yr.lo - margin;
  f.y1 = chart.y_max ? *chart.y_max : yr.hi + margin;
  f.left = kLeft;
  f.right = chart.width_px - kRight;
  f.top = kTop;
  f.bottom = chart.height_px - kBottom;
  return f;
}

void DrawAxes(const Chart& chart, const Frame& f, std::ostringstream& svg) {
  const std::vector<double> yt = NiceTicks(f.y0, f.y1);
  const double ystep = yt.size() > 1 ? yt[1] - yt[0] : 1.0;
  for (double y : yt) {
    svg << "<line x1=\"" << Num(f.left) << "\" y1=\"" << Num(f.Py(y)) << "\" x2=\"" << Num(f.right) << "\" y2=\""
        << Num(f.Py(y)) << "\" stroke=\"#e0e0e0\"/>\n";
    svg << "<text x=\"" << Num(f.left - 6) << "\" y=\"" << Num(f.Py(y) + 4) << "\" text-anchor=\"end\">"
        << TickLabel(y, ystep) << "</text>\n";
  }
  if (f.y0 < 0 && f.y1 > 0) {
    svg << "<line x1=\"" << Num(f.left) << "\" y1=\"" << Num(f.Py(0)) << "\" x2=\"" << Num(f.right) << "\" y2=\""
        << Num(f.Py(0)) << "\" stroke=\"#606060\"/>\n";
  }
  if (!chart.categories.empty()) {
    const bool rotate = chart.categories.size() > 8;
    for (size_t i = 0; i < chart.categories.size(); ++i) {
      const double x = f.Px(static_cast<double>(i)), y = f.bottom + 16;
      svg << "<text x=\"" << Num(x) << "\" y=\"" << Num(y) << "\" text-anchor=\"" << (rotate ? "end" : "middle")
          << "\"" << (rotate ? " transform=\"rotate(-45 " + Num(x) + " " + Num(y) + ")\"" : "") << ">"
          << Escape(chart.categories[i]) << "</text>\n";
    }
  } else {
    const std::vector<double> xt = NiceTicks(f.x0, f.x1);
    const double xstep = xt.size() > 1 ? xt[1] - xt[0] : 1.0;
    for (double x : xt) {
      svg << "<line x1=\"" << Num(f.Px(x)) << "\" y1=\"" << Num(f.bottom) << "\" x2=\"" << Num(f.Px(x))
          << "\" y2=\"" << Num(f.bottom + 5) << "\" stroke=\"#000\"/>\n";
      svg << "<text x=\"" << Num(f.Px(x)) << "\" y=\"" << Num(f.bottom + 18) << "\" text-anchor=\"middle\">"
          << TickLabel(x, xstep) << "</text>\n";
    }
  }
  svg << "<rect x=\"" << Num(f.left) << "\" y=\"" << Num(f.top) << "\" width=\"" << Num(f.right - f.left)
      << "\" height=\"" << Num(f.bottom - f.top) << "\" fill=\"none\" stroke=\"#000\"/>\n";
  svg << "<text x=\"" << Num(0.5 * (f.left + f.right)) << "\" y=\"" << chart.height_px - 8
      << "\" text-anchor=\"middle\">" << Escape(chart.x_label) << "</text>\n";
  const double yc = 0.5 * (f.top + f.bottom);
  svg << "<text x=\"16\" y=\"" << Num(yc) << "\" text-anchor=\"middle\" transform=\"rotate(-90 16 " << Num(yc)
      << ")\">" << Escape(chart.y_label) << "</text>\n";
  svg << "<text x=\"" << Num(0.5 * chart.width_px) << "\" y=\"24\" text-anchor=\"middle\" font-size=\"15\">"
      << Escape(chart.title) << "</text>\n";
}

void DrawSeries(const Chart& chart, const Frame& f, std::ostringstream& svg) {
  size_t num_bar_series = 0;
  for (const auto& s : chart.series) num_bar_series += s.style == SeriesStyle::kBar;
  if (!chart.group_bars) num_bar_series = 1;
  const double group_width = 0.8, bar_width = group_width / std::max<size_t>(1, num_bar_series);
  size_t bar_index = 0;
  svg << "<g clip-path=\"url(#plot-area)\">\n";
  for (size_t si = 0; si < chart.series.size(); ++si) {
    const Series& s = chart.series[si];
    const std::string color = ColorOf(s, si);
    if (s.style == SeriesStyle::kBar) {
      const double shift = chart.group_bars ? -0.5 * group_width + (bar_index++ + 0.5) * bar_width : 0.0;
      for (size_t i = 0; i < s.y.size(); ++i) {
        if (!std::isfinite(s.y[i])) continue;
        const double xa = f.Px(XOf(s, i) + shift - 0.5 * bar_width), xb = f.Px(XOf(s, i) + shift + 0.5 * bar_width);
        const double ya = f.Py(std::max(0.0, s.y[i])), yb = f.Py(std::min(0.0, s.y[i]));
        svg << "<rect x=\"" << Num(xa) << "\" y=\"" << Num(ya) << "\" width=\"" << Num(xb - xa) << "\" height=\""
            << Num(std::max(0.5, yb - ya)) << "\" fill=\"" << color << "\"/>\n";
      }
    } else if (s.style == SeriesStyle::kLine) {
      svg << "<polyline fill=\"none\" stroke=\"" << color << "\" stroke-width=\"1.5\" points=\"";
      for (size_t i = 0; i < s.y.size(); ++i) {
        if (std::isfinite(s.y[i])) svg << Num(f.Px(XOf(s, i))) << "," << Num(f.Py(s.y[i])) << " ";
      }
      svg << "\"/>\n";
    } else {
      for (size_t i = 0; i < s.y.size(); ++i) {
        if (!std::isfinite(s.y[i])) continue;
        svg << "<circle cx=\"" << Num(f.Px(XOf(s, i))) << "\" cy=\"" << Num(f.Py(s.y[i])) << "\" r=\"3\" fill=\""
            << color << "\"/>\n";
      }
    }
  }
  for (const auto& r : chart.reference_lines) {
    svg << "<line x1=\"" << Num(f.left) << "\" y1=\"" << Num(f.Py(r.y)) << "\" x2=\"" << Num(f.right) << "\" y2=\""
        << Num(f.Py(r.y)) << "\" stroke=\"#808080\" stroke-dasharray=\"6,4\"/>\n";
    svg << "<text x=\"" << Num(f.right - 4) << "\" y=\"" << Num(f.Py(r.y) - 4) << "\" text-anchor=\"end\" fill=\"#606060\">"
        << Escape(r.label) << "</text>\n";
  }
  svg << "</g>\n";
}

void DrawLegend(const Chart& chart, const Frame& f, std::ostringstream& svg) {
  double y = f.top + 16;
  for (size_t si = 0; si < chart.series.size(); ++si) {
    const Series& s = chart.series[si];
    if (s.label.empty()) continue;
    svg << "<rect x=\"" << Num(f.left + 10) << "\" y=\"" << Num(y - 9) << "\" width=\"12\" height=\"10\" fill=\""
        << ColorOf(s, si) << "\"/>\n";
    svg << "<text x=\"" << Num(f.left + 28) << "\" y=\"" << Num(y) << "\">" << Escape(s.label) << "</text>\n";
    y += 16;
  }
}

}  // namespace

void Chart::Check() const {
  if (width_px < 200 || height_px < 150) throw InputError("plot: width_px >= 200 and height_px >= 150 required");
  if (y_min && y_max && !(*y_min < *y_max)) throw InputError("plot: y_min must be < y_max");
  for (const auto& s : series) {
    if (!s.x.empty() && s.x.size() != s.y.size()) {
      throw InputError("plot: series '" + s.label + "' has " + std::to_string(s.x.size()) + " x and " +
                       std::to_string(s.y.size()) + " y values");
    }
  }
}

std::vector<double> NiceTicks(double lo, double hi, int target_count) {
  if (!(hi > lo) || !std::isfinite(lo) || !std::isfinite(hi)) return {lo};
  const double raw = (hi - lo) / std::max(1, target_count);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    step = m * mag;
    if (step >= raw) break;
  }
  std::vector<double> ticks;
  for (double t = std::ceil(lo / step - 1e-9) * step; t <= hi + 1e-9 * step; t += step) {
    ticks.push_back(std::abs(t) < 1e-12 * step ? 0.0 : t);
  }
  return ticks;
}

std::string RenderSvg(const Chart& chart) {
  chart.Check();
  const Frame f = MakeFrame(chart);
  std::ostringstream svg;
  svg << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      << "<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"" << chart.width_px << "\" height=\""
      << chart.height_px << "\" viewBox=\"0 0 " << chart.width_px << " " << chart.height_px
      << "\" font-family=\"sans-serif\" font-size=\"12\">\n"
      << "<defs><clipPath id=\"plot-area\"><rect x=\"" << Num(f.left) << "\" y=\"" << Num(f.top) << "\" width=\""
      << Num(f.right - f.left) << "\" height=\"" << Num(f.bottom - f.top) << "\"/></clipPath></defs>\n"
      << "<rect width=\"100%\" height=\"100%\" fill=\"#ffffff\"/>\n";
  DrawAxes(chart, f, svg);
  DrawSeries(chart, f, svg);
  DrawLegend(chart, f, svg);
  svg << "</svg>\n";
  return svg.str();
}

void WriteSvg(const Chart& chart, const std::string& path) {
  const std::string text = RenderSvg(chart);
  std::ofstream out(path);
  if (!out) throw InputError("cannot write plot '" + path + "'");
  out << text;
  if (!out) throw InputError("error writing plot '" + path + "'");
}

}  // namespace psfm::plot
