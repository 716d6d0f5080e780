#include "tools/svg_plot.h"

#include <cmath>

#include <gtest/gtest.h>

#include "core/check.h"

namespace psfm::plot {
namespace {

size_t Count(const std::string& text, const std::string& needle) {
  size_t n = 0;
  for (size_t p = text.find(needle); p != std::string::npos; p = text.find(needle, p + 1)) ++n;
  return n;
}

TEST(NiceTicks, RoundStepsCoverTheRange) {
  EXPECT_EQ(NiceTicks(0, 10, 6), (std::vector<double>{0, 2, 4, 6, 8, 10}));
  // Step 0.01 (a 1-2-5 multiple), ticks inside [-0.013, 0.041], zero exactly zero.
  const std::vector<double> expected = {-0.01, 0, 0.01, 0.02, 0.03, 0.04};
  const auto t = NiceTicks(-0.013, 0.041, 6);
  ASSERT_EQ(t.size(), expected.size());
  for (size_t i = 0; i < t.size(); ++i) EXPECT_NEAR(t[i], expected[i], 1e-12);
  EXPECT_EQ(t[1], 0.0);
}

TEST(RenderSvg, DrawsEveryBarAndLabel) {
  Chart c;
  c.title = "Check-point residuals, X";
  c.y_label = "residual (m)";
  c.categories = {"gcp_1", "gcp_2", "gcp_3"};
  c.series.push_back({"X", SeriesStyle::kBar, {}, {0.01, -0.02, 0.005}, ""});
  c.reference_lines.push_back({0.07, "1 GSD"});
  const std::string svg = RenderSvg(c);
  EXPECT_NE(svg.find("<svg"), std::string::npos);
  EXPECT_NE(svg.find("</svg>"), std::string::npos);
  for (const char* label : {"gcp_1", "gcp_2", "gcp_3", "Check-point residuals, X", "residual (m)", "1 GSD"})
    EXPECT_NE(svg.find(label), std::string::npos) << label;
  EXPECT_GE(Count(svg, "<rect"), 3u);
}

// Hand-computed geometry. Canvas 720 x 420, margins 72 / 24 / 44 / 64: plot box x 72..696,
// y 44..356. Three categories span x -0.5..2.5 (208 px per category); y fixed to -0.1..0.1
// (1560 px per unit, y = 0 at 200 px).
TEST(RenderSvg, BarsAreAtTheirValues) {
  Chart c;
  c.categories = {"a", "b", "c"};
  c.y_min = -0.1;
  c.y_max = 0.1;
  c.series.push_back({"X", SeriesStyle::kBar, {}, {0.05, -0.02, 0.1}, ""});
  c.reference_lines.push_back({0.025, "ref"});
  const std::string svg = RenderSvg(c);
  // Bar width 0.8 category = 166.4 px, centred on the category; from 0 to the value.
  EXPECT_NE(svg.find("<rect x=\"92.80\" y=\"122.00\" width=\"166.40\" height=\"78.00\" fill=\"#1f77b4\"/>"),
            std::string::npos) << svg;
  EXPECT_NE(svg.find("<rect x=\"300.80\" y=\"200.00\" width=\"166.40\" height=\"31.20\" fill=\"#1f77b4\"/>"),
            std::string::npos);
  EXPECT_NE(svg.find("<rect x=\"508.80\" y=\"44.00\" width=\"166.40\" height=\"156.00\" fill=\"#1f77b4\"/>"),
            std::string::npos);
  // The dashed reference line at y = 0.025 -> 161 px, and the zero axis at 200 px.
  EXPECT_NE(svg.find("<line x1=\"72.00\" y1=\"161.00\" x2=\"696.00\" y2=\"161.00\" stroke=\"#808080\" "
                     "stroke-dasharray=\"6,4\"/>"),
            std::string::npos);
  EXPECT_NE(svg.find("<line x1=\"72.00\" y1=\"200.00\" x2=\"696.00\" y2=\"200.00\" stroke=\"#606060\"/>"),
            std::string::npos);
  // y ticks every 0.05 with two decimals, at their pixel rows (label 4 px below the grid line).
  for (const char* tick : {">-0.10<", ">-0.05<", ">0.00<", ">0.05<", ">0.10<"}) EXPECT_EQ(Count(svg, tick), 1u) << tick;
  EXPECT_NE(svg.find("<text x=\"66.00\" y=\"126.00\" text-anchor=\"end\">0.05</text>"), std::string::npos);
  // Category labels centred under the bars.
  EXPECT_NE(svg.find("<text x=\"384.00\" y=\"372.00\" text-anchor=\"middle\">b</text>"), std::string::npos);
}

TEST(RenderSvg, GroupedBarsSitSideBySide) {
  Chart c;
  c.categories = {"a", "b", "c"};
  c.y_min = -0.1;
  c.y_max = 0.1;
  c.series.push_back({"X", SeriesStyle::kBar, {}, {0.05, 0.05, 0.05}, ""});
  c.series.push_back({"Y", SeriesStyle::kBar, {}, {0.05, 0.05, 0.05}, "#00ff00"});
  const std::string svg = RenderSvg(c);
  // Each 0.4 category (83.2 px) wide: X left of the centre, Y right of it.
  EXPECT_NE(svg.find("<rect x=\"92.80\" y=\"122.00\" width=\"83.20\" height=\"78.00\" fill=\"#1f77b4\"/>"),
            std::string::npos) << svg;
  EXPECT_NE(svg.find("<rect x=\"176.00\" y=\"122.00\" width=\"83.20\" height=\"78.00\" fill=\"#00ff00\"/>"),
            std::string::npos);
  // Legend: one swatch per labelled series, in its colour.
  EXPECT_EQ(Count(svg, "width=\"12\" height=\"10\""), 2u);
  EXPECT_NE(svg.find(">Y</text>"), std::string::npos);
}

// x 0..2 and y 0..2 map to 72..696 and 356..44: 312 px and 156 px per unit.
TEST(RenderSvg, LineAndScatterPointsAreAtTheirData) {
  Chart c;
  c.y_min = 0;
  c.y_max = 2;
  c.series.push_back({"line", SeriesStyle::kLine, {0, 1, 2}, {0, 1, 2}, ""});
  c.series.push_back({"", SeriesStyle::kScatter, {0.5, 1.5, 1.0}, {0.5, std::nan(""), 1.5}, ""});
  const std::string svg = RenderSvg(c);
  EXPECT_NE(svg.find("points=\"72.00,356.00 384.00,200.00 696.00,44.00 \""), std::string::npos) << svg;
  // Non-finite values are skipped; the unlabelled series has no legend entry.
  EXPECT_EQ(Count(svg, "<circle"), 2u);
  EXPECT_NE(svg.find("<circle cx=\"228.00\" cy=\"278.00\" r=\"3\" fill=\"#d62728\"/>"), std::string::npos);
  EXPECT_NE(svg.find("<circle cx=\"384.00\" cy=\"122.00\" r=\"3\" fill=\"#d62728\"/>"), std::string::npos);
  EXPECT_EQ(Count(svg, "width=\"12\" height=\"10\""), 1u);
  // Numeric x ticks 0, 0.5, ..., 2 (step 0.5 for the target of 6).
  for (const char* tick : {">0.0<", ">0.5<", ">1.0<", ">1.5<", ">2.0<"}) EXPECT_GE(Count(svg, tick), 1u) << tick;
}

TEST(RenderSvg, DefaultRangeHasAFivePercentMargin) {
  Chart c;
  c.series.push_back({"s", SeriesStyle::kLine, {0, 1}, {10, 30}, ""});
  // y 10..30 plus 1 on each side: 9..31 over 312 px; x 0..1 over 624 px.
  const std::string svg = RenderSvg(c);
  EXPECT_NE(svg.find("points=\"72.00,341.82 696.00,58.18 \""), std::string::npos) << svg;
}

TEST(RenderSvg, EscapesMarkupInLabels) {
  Chart c;
  c.title = "a < b & c";
  c.series.push_back({"s", SeriesStyle::kLine, {0, 1, 2}, {1, 2, 3}, ""});
  const std::string svg = RenderSvg(c);
  EXPECT_NE(svg.find("a &lt; b &amp; c"), std::string::npos);
  EXPECT_EQ(svg.find("a < b"), std::string::npos);
}

TEST(Chart, CheckNamesTheBadField) {
  Chart c;
  c.series.push_back({"s", SeriesStyle::kLine, {0, 1}, {1, 2, 3}, ""});
  EXPECT_THROW(c.Check(), InputError);
}

}  // namespace
}  // namespace psfm::plot
