#include "geometry/geodesy.h"

#include <cmath>

#include <gtest/gtest.h>

namespace psfm {
namespace {

TEST(Wgs84ToEcef, HandMadePoints) {
  // Equator / prime meridian: (a + h, 0, 0); the pole: (0, 0, b + h) with b = a (1 - f).
  EXPECT_LT((Wgs84ToEcef({0, 0, 100}) - Eigen::Vector3d(6378237.0, 0, 0)).norm(), 1e-6);
  EXPECT_LT((Wgs84ToEcef({90, 0, 0}) - Eigen::Vector3d(0, 0, 6356752.314245)).norm(), 1e-5);
  EXPECT_LT((Wgs84ToEcef({0, 90, 0}) - Eigen::Vector3d(0, 6378137.0, 0)).norm(), 1e-6);
}

TEST(Wgs84ToEnu, AxesAndMetricDistances) {
  const Eigen::Vector3d ref(46.5, 6.6, 400);
  EXPECT_LT(Wgs84ToEnu(ref, ref).norm(), 1e-9);
  const Eigen::Vector3d up = Wgs84ToEnu({46.5, 6.6, 450}, ref);
  EXPECT_LT((up - Eigen::Vector3d(0, 0, 50)).norm(), 1e-6);
  // 0.001 deg of latitude at 46.5 deg: M * 0.001 * pi / 180, M = a (1 - e2) / (1 - e2 sin^2)^1.5.
  const double e2 = (1 / 298.257223563) * (2 - 1 / 298.257223563), s = std::sin(46.5 * M_PI / 180);
  const double m = 6378137.0 * (1 - e2) / std::pow(1 - e2 * s * s, 1.5);
  const Eigen::Vector3d north = Wgs84ToEnu({46.501, 6.6, 400}, ref);
  EXPECT_NEAR(north.y(), (m + 400) * 0.001 * M_PI / 180, 1e-3);  // at 400 m above the ellipsoid
  EXPECT_NEAR(north.x(), 0, 1e-9);
  EXPECT_NEAR(north.z(), -north.y() * north.y() / (2 * (m + 400)), 1e-3);  // the tangent plane leaves the ellipsoid
  const Eigen::Vector3d east = Wgs84ToEnu({46.5, 6.601, 400}, ref);
  EXPECT_GT(east.x(), 76);  // N cos(lat) * 0.001 deg = 76.7 m
  EXPECT_LT(east.x(), 77);
  EXPECT_NEAR(east.y(), 0, 1e-3);
}

TEST(Wgs84ToEnuAtMean, CentresOnTheMean) {
  EXPECT_TRUE(Wgs84ToEnuAtMean({}).empty());
  const auto enu = Wgs84ToEnuAtMean({{10.0, 20.0, 100}, {10.002, 20.002, 120}});
  ASSERT_EQ(enu.size(), 2u);
  EXPECT_LT((enu[0] + enu[1]).norm(), 0.01);
  EXPECT_NEAR((enu[1] - enu[0]).head<2>().norm(), std::hypot(221.1, 219.2), 1.0);
}

}  // namespace
}  // namespace psfm
