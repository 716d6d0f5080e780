#include "geometry/convex_hull.h"

#include <gtest/gtest.h>

namespace psfm {
namespace {

using Points = std::vector<Eigen::Vector2d>;

TEST(ConvexHull, SquareWithInteriorCollinearAndDuplicatePoints) {
  const Points points = {{2, 2}, {0, 0}, {4, 0}, {4, 4}, {0, 4},   // corners (after an interior point)
                         {1, 1}, {3, 2}, {2, 3},                    // interior
                         {2, 0}, {4, 2}, {2, 4}, {0, 2}, {1, 0},    // on the edges (collinear)
                         {4, 4}, {0, 0}, {2, 2}};                   // duplicates
  const Points hull = ConvexHull(points);
  const Points expected = {{0, 0}, {4, 0}, {4, 4}, {0, 4}};  // CCW from lowest x, then lowest y
  EXPECT_EQ(hull, expected);
  EXPECT_DOUBLE_EQ(PolygonArea(hull), 16.0);
}

TEST(ConvexHull, Triangle) {
  const Points hull = ConvexHull({{0, 0}, {1, 3}, {3, 0}, {1, 1}});
  const Points expected = {{0, 0}, {3, 0}, {1, 3}};
  EXPECT_EQ(hull, expected);
  EXPECT_DOUBLE_EQ(PolygonArea(hull), 4.5);
}

TEST(ConvexHull, DegenerateInputs) {
  EXPECT_TRUE(ConvexHull({}).empty());
  EXPECT_EQ(ConvexHull({{1, 2}}), Points({{1, 2}}));
  EXPECT_EQ(ConvexHull({{1, 2}, {1, 2}, {1, 2}}), Points({{1, 2}}));
  // Collinear points: the segment between the extreme points.
  EXPECT_EQ(ConvexHull({{2, 2}, {0, 0}, {1, 1}, {3, 3}}), Points({{0, 0}, {3, 3}}));
  EXPECT_EQ(ConvexHull({{0, 5}, {0, 1}, {0, 3}}), Points({{0, 1}, {0, 5}}));
  EXPECT_DOUBLE_EQ(PolygonArea(ConvexHull({{2, 2}, {0, 0}, {1, 1}})), 0.0);
}

TEST(ConvexHull, HullContainsAllPointsAndIsConvex) {
  Points points;
  for (int i = 0; i < 200; ++i) {
    const double a = 0.37 * i, r = 1.0 + 0.5 * std::sin(1.7 * i);
    points.emplace_back(r * std::cos(a), r * std::sin(a));
  }
  const Points hull = ConvexHull(points);
  ASSERT_GE(hull.size(), 3u);
  for (size_t i = 0; i < hull.size(); ++i) {
    const Eigen::Vector2d& a = hull[i];
    const Eigen::Vector2d& b = hull[(i + 1) % hull.size()];
    for (const auto& p : points) {
      const double cross = (b.x() - a.x()) * (p.y() - a.y()) - (b.y() - a.y()) * (p.x() - a.x());
      EXPECT_GE(cross, -1e-12);  // every point on the left of (or on) each CCW edge
    }
  }
}

TEST(PolygonArea, KnownPolygons) {
  EXPECT_DOUBLE_EQ(PolygonArea({}), 0.0);
  EXPECT_DOUBLE_EQ(PolygonArea({{0, 0}, {1, 0}}), 0.0);
  // Clockwise order gives the same absolute area.
  EXPECT_DOUBLE_EQ(PolygonArea({{0, 0}, {0, 3}, {2, 3}, {2, 0}}), 6.0);
  // A non-convex L shape: 3x3 minus 2x2.
  EXPECT_DOUBLE_EQ(PolygonArea({{0, 0}, {3, 0}, {3, 1}, {1, 1}, {1, 3}, {0, 3}}), 5.0);
}

}  // namespace
}  // namespace psfm
