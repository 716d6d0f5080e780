#include "mapper/spread_score.h"

#include <vector>

#include <gtest/gtest.h>

namespace psfm {
namespace {

TEST(SpreadScore, ExactOnHandMadeCases) {
  const Camera camera = Camera::Pinhole(1, 160, 160, 100, 100, 79.5, 79.5);
  EXPECT_EQ(SpreadScore(camera, {}), 0.0);
  // One feature: one cell per level, 1/4, 1/16, 1/64, 1/256 weighted by 2, 4, 8, 16.
  EXPECT_NEAR(SpreadScore(camera, {{5, 5}}), (2 / 4. + 4 / 16. + 8 / 64. + 16 / 256.) / 30, 1e-15);
  // One feature at the centre of each cell of a 4 x 4 grid: full at levels 1-2, 16 cells above.
  std::vector<Eigen::Vector2d> grid;
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 4; ++x) grid.emplace_back(20 + 40 * x, 20 + 40 * y);
  EXPECT_NEAR(SpreadScore(camera, grid), (2 + 4 + 8 * 16 / 64. + 16 * 16 / 256.) / 30, 1e-15);
  // Features outside the image are clamped into the border cells, not dropped.
  EXPECT_EQ(SpreadScore(camera, {{-50, -50}}), SpreadScore(camera, {{0, 0}}));
  // More levels reward finer spread less for a single feature.
  EXPECT_LT(SpreadScore(camera, {{5, 5}}, 6), SpreadScore(camera, {{5, 5}}, 2));
}

}  // namespace
}  // namespace psfm
