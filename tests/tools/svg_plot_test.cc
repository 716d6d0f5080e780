#include "tools/svg_plot.h"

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
