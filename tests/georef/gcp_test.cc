#include "georef/gcp.h"

#include <filesystem>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "core/check.h"
#include "testing/georef_temp_dir.h"

namespace psfm {
namespace {

GcpList Parse(const std::string& text) {
  std::istringstream in(text);
  return ParseGcpList(in, "gcp_list.txt");
}

std::string ParseError(const std::string& text) {
  try {
    Parse(text);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(ParseGcpList, NamedPointsGroupObservations) {
  const GcpList gcps = Parse(
      "EPSG:32632\n"
      "# a comment\n"
      "544256.7 5320919.9 5.5 3044 2622 IMG_0525.jpg gcp01\n"
      "\n"
      "544256.7 5320919.9 5.5 1000.25 20.5 IMG_0526.jpg gcp01 extra field\n"
      "544300 5320950 7 10 20 IMG_0527.jpg gcp02\n");
  EXPECT_EQ(gcps.crs, "EPSG:32632");
  ASSERT_EQ(gcps.points.size(), 2u);
  EXPECT_EQ(gcps.points[0].name, "gcp01");
  EXPECT_DOUBLE_EQ(gcps.points[0].xyz.x(), 544256.7);
  EXPECT_DOUBLE_EQ(gcps.points[0].xyz.z(), 5.5);
  ASSERT_EQ(gcps.points[0].observations.size(), 2u);
  EXPECT_EQ(gcps.points[0].observations[1].image_name, "IMG_0526.jpg");
  EXPECT_DOUBLE_EQ(gcps.points[0].observations[1].xy.x(), 1000.25);
  EXPECT_EQ(gcps.points[0].observations[1].line, 5);
  EXPECT_EQ(gcps.Find("gcp02"), 1);
  EXPECT_EQ(gcps.Find("nope"), -1);
}

TEST(ParseGcpList, UnnamedPointsGroupedByCoordinates) {
  const GcpList gcps = Parse(
      "WGS84 UTM 32N\n"
      "1 2 3 10 10 a.jpg\n"
      "4 5 6 11 11 a.jpg\n"
      "1 2 3 12 12 b.jpg\n");
  ASSERT_EQ(gcps.points.size(), 2u);
  EXPECT_EQ(gcps.points[0].name, "gcp_1");
  EXPECT_EQ(gcps.points[1].name, "gcp_2");
  EXPECT_EQ(gcps.points[0].observations.size(), 2u);
  EXPECT_EQ(gcps.points[1].observations.size(), 1u);
}

TEST(ParseGcpList, MalformedLinesNameFileAndLine) {
  EXPECT_NE(ParseError("EPSG:32632\n1 2 3 4 5 a.jpg p\n1 2 3 4 5\n").find("gcp_list.txt:3:"), std::string::npos);
  const std::string bad_number = ParseError("EPSG:32632\n1 2 x 4 5 a.jpg p\n");
  EXPECT_NE(bad_number.find("gcp_list.txt:2:"), std::string::npos);
  EXPECT_NE(bad_number.find("geo_z"), std::string::npos);
  EXPECT_NE(ParseError("EPSG:32632\n1 2 3 nan 5 a.jpg p\n").find("im_x"), std::string::npos);
  const std::string conflict = ParseError("EPSG:32632\n1 2 3 4 5 a.jpg p\n1 2 3.5 4 5 b.jpg p\n");
  EXPECT_NE(conflict.find("'p'"), std::string::npos);
  EXPECT_NE(conflict.find("line 2"), std::string::npos);
  EXPECT_NE(ParseError("").find("empty"), std::string::npos);
  EXPECT_NE(ParseError("EPSG:32632\n# nothing\n").find("no GCP observation"), std::string::npos);
}

TEST(ReadGcpList, WriteReadRoundTrip) {
  GcpList gcps;
  gcps.crs = "EPSG:32633";
  gcps.points.push_back({"cp1", Eigen::Vector3d(400000.125, 5000000.5, 312.25), {{"img1.jpg", {100.5, 200.25}, 0}}});
  gcps.points[0].observations.push_back({"img2.jpg", {300.0, 400.125}, 0});
  const std::filesystem::path dir = testing::GeorefTempDir("gcp_test");
  const std::string path = (dir / "gcp_list.txt").string();
  WriteGcpList(gcps, path);
  const GcpList read = ReadGcpList(path);
  EXPECT_EQ(read.crs, "EPSG:32633");
  ASSERT_EQ(read.points.size(), 1u);
  EXPECT_NEAR((read.points[0].xyz - gcps.points[0].xyz).norm(), 0, 1e-4);
  ASSERT_EQ(read.points[0].observations.size(), 2u);
  EXPECT_NEAR(read.points[0].observations[1].xy.y(), 400.125, 1e-3);
  EXPECT_EQ(read.source, path);
  std::filesystem::remove_all(dir);
  EXPECT_THROW(ReadGcpList((dir / "missing.txt").string()), InputError);
}

TEST(ParseControlList, TrimsSkipsAndDeduplicates) {
  std::istringstream in("# control points\n  gcp_1 \n\ngcp_3\ngcp_1\ngcp_8\r\n");
  const std::vector<std::string> names = ParseControlList(in, "control.txt");
  EXPECT_EQ(names, (std::vector<std::string>{"gcp_1", "gcp_3", "gcp_8"}));
  std::istringstream bad("gcp_1\ngcp 2\n");
  try {
    ParseControlList(bad, "control.txt");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("control.txt:2:"), std::string::npos);
  }
  EXPECT_THROW(ReadControlList("/nonexistent/control.txt"), InputError);
}

}  // namespace
}  // namespace psfm
