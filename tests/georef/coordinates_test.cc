#include "georef/coordinates.h"

#include <string>

#include <gtest/gtest.h>

#include "core/check.h"

namespace psfm {
namespace {

std::string ErrorOf(const std::string& crs) {
  try {
    CrsTransformer t(crs);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(NormalizeCrsDefinition, OdmUtmHeaders) {
  EXPECT_EQ(NormalizeCrsDefinition("WGS84 UTM 32N"), "EPSG:32632");
  EXPECT_EQ(NormalizeCrsDefinition("  wgs84 utm 5s "), "EPSG:32705");
  EXPECT_EQ(NormalizeCrsDefinition("EPSG:2056"), "EPSG:2056");
  EXPECT_EQ(NormalizeCrsDefinition("+proj=utm +zone=32 +datum=WGS84"), "+proj=utm +zone=32 +datum=WGS84");
  EXPECT_THROW(NormalizeCrsDefinition("WGS84 UTM 61N"), InputError);
  EXPECT_THROW(NormalizeCrsDefinition("WGS84 UTM 32X"), InputError);
  EXPECT_THROW(NormalizeCrsDefinition("WGS84 UTM"), InputError);
}

TEST(UtmCrsForLonLat, Zones) {
  EXPECT_EQ(UtmCrsForLonLat(9.0, 48.0), "EPSG:32632");
  EXPECT_EQ(UtmCrsForLonLat(-122.4, 37.8), "EPSG:32610");
  EXPECT_EQ(UtmCrsForLonLat(151.2, -33.9), "EPSG:32756");
  EXPECT_EQ(UtmCrsForLonLat(-180.0, 10.0), "EPSG:32601");
  EXPECT_EQ(UtmCrsForLonLat(180.0, 10.0), "EPSG:32660");
}

TEST(CrsTransformer, UtmCentralMeridianValues) {
  CrsTransformer utm("EPSG:32632");
  EXPECT_FALSE(utm.IsGeographic());
  // On the central meridian (9 deg E): easting 500000 m; northing = 0.9996 x meridian arc.
  const Eigen::Vector3d equator = utm.FromWgs84(Eigen::Vector3d(0.0, 9.0, 123.0));
  EXPECT_NEAR(equator.x(), 500000.0, 1e-6);
  EXPECT_NEAR(equator.y(), 0.0, 1e-6);
  EXPECT_DOUBLE_EQ(equator.z(), 123.0);  // heights pass through
  const Eigen::Vector3d p48 = utm.FromWgs84(Eigen::Vector3d(48.0, 9.0, 0.0));
  EXPECT_NEAR(p48.x(), 500000.0, 1e-6);
  EXPECT_NEAR(p48.y(), 5316300.2244, 2e-3);  // Krueger series, computed independently
  // East of the meridian the easting grows.
  EXPECT_GT(utm.FromWgs84(Eigen::Vector3d(48.0, 9.1, 0.0)).x(), 500000.0 + 7000.0);
}

TEST(CrsTransformer, RoundTripAndEquivalentDefinitions) {
  CrsTransformer epsg("EPSG:32632");
  CrsTransformer odm("WGS84 UTM 32N");
  CrsTransformer proj_string("+proj=utm +zone=32 +datum=WGS84 +units=m +no_defs");
  const Eigen::Vector3d lla(47.3769, 8.5417, 408.0);
  const Eigen::Vector3d a = epsg.FromWgs84(lla);
  EXPECT_EQ(odm.definition(), "EPSG:32632");
  EXPECT_NEAR((odm.FromWgs84(lla) - a).norm(), 0, 1e-6);
  EXPECT_NEAR((proj_string.FromWgs84(lla) - a).norm(), 0, 1e-3);
  const Eigen::Vector3d back = epsg.ToWgs84(a);
  EXPECT_NEAR(back.x(), lla.x(), 1e-9);
  EXPECT_NEAR(back.y(), lla.y(), 1e-9);
  EXPECT_NEAR(back.z(), lla.z(), 1e-9);
}

TEST(CrsTransformer, GeographicCrsIsLonLat) {
  CrsTransformer wgs84("EPSG:4326");
  EXPECT_TRUE(wgs84.IsGeographic());
  const Eigen::Vector3d p = wgs84.FromWgs84(Eigen::Vector3d(47.5, 8.25, 10.0));
  EXPECT_NEAR(p.x(), 8.25, 1e-12);  // longitude first (visualisation order)
  EXPECT_NEAR(p.y(), 47.5, 1e-12);
}

TEST(CrsTransformer, UnknownCrsNamesTheDefinition) {
  EXPECT_NE(ErrorOf("EPSG:999999").find("EPSG:999999"), std::string::npos);
  EXPECT_NE(ErrorOf("not a crs").find("'not a crs'"), std::string::npos);
  EXPECT_NE(ErrorOf("EPSG:4978").find("neither projected nor geographic"), std::string::npos);  // geocentric
}

TEST(RoundedMeanOffset, RoundsHorizontalMeanAndZeroesHeight) {
  const Eigen::Vector3d o = RoundedMeanOffset({{501234.0, 5001649.0, 300.0}, {501300.0, 5001700.0, 320.0}});
  EXPECT_DOUBLE_EQ(o.x(), 501300.0);
  EXPECT_DOUBLE_EQ(o.y(), 5001700.0);
  EXPECT_DOUBLE_EQ(o.z(), 0.0);
  EXPECT_EQ(RoundedMeanOffset({}), Eigen::Vector3d::Zero());
  EXPECT_DOUBLE_EQ(RoundedMeanOffset({{1234.4, 0, 0}}, 1.0).x(), 1234.0);
}

TEST(Wgs84ToLocalFrame, AutomaticUtmZoneAndSmallLocalCoordinates) {
  LocalFrame frame;
  const std::vector<Eigen::Vector3d> lla = {{47.3769, 8.5417, 408.0}, {47.3779, 8.5437, 410.0}};
  const std::vector<Eigen::Vector3d> local = Wgs84ToLocalFrame(lla, "", &frame);
  EXPECT_EQ(frame.crs, "EPSG:32632");
  ASSERT_EQ(local.size(), 2u);
  EXPECT_LT(local[0].head<2>().norm(), 500.0);
  EXPECT_DOUBLE_EQ(local[1].z(), 410.0);
  CrsTransformer utm("EPSG:32632");
  EXPECT_NEAR((frame.ToCrs(local[1]) - utm.FromWgs84(lla[1])).norm(), 0, 1e-6);
  // Distance between the two points is preserved (about 180 m).
  EXPECT_NEAR((local[1] - local[0]).norm(), (utm.FromWgs84(lla[1]) - utm.FromWgs84(lla[0])).norm(), 1e-6);
  EXPECT_THROW(Wgs84ToLocalFrame(lla, "EPSG:4326", &frame), InputError);
}

}  // namespace
}  // namespace psfm
