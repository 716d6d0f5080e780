// Regression tests for inputs found by the libFuzzer targets (tests/fuzz/) in the mapper
// layer's parsers (ply_fuzz, colmap_*_fuzz, gcp_list_fuzz, control_list_fuzz).
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "core/check.h"
#include "scene/ply.h"

namespace psfm {
namespace {

std::string MessageOf(const std::string& ply) {
  std::istringstream in(ply, std::ios::binary);
  try {
    ParsePly(in, "cloud.ply");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

const char kXyzHeader[] = "property double x\nproperty double y\nproperty double z\n";

// ply_fuzz: a vertex count beyond long long (the stream saturates it) or far beyond the data
// was allocated up front: std::length_error / bad_alloc escaped ReadPly (an "internal error").
TEST(PlyFuzzRegression, HugeVertexCountIsAnInputError) {
  const std::string overflow = "ply\nformat binary_little_endian 1.0\nelement vertex 3333333333333333333333333\n" +
                               std::string(kXyzHeader) + "end_header\n";
  EXPECT_NE(MessageOf(overflow).find("cloud.ply:3: bad element count"), std::string::npos) << MessageOf(overflow);

  std::string big = "ply\nformat binary_little_endian 1.0\nelement vertex 1000000000000000000\n" +
                    std::string(kXyzHeader) + "end_header\n";
  const double xyz[3] = {1, 2, 3};
  big.append(reinterpret_cast<const char*>(xyz), sizeof(xyz));
  EXPECT_NE(MessageOf(big).find("binary data ends after 1 of 1000000000000000000 vertices"), std::string::npos)
      << MessageOf(big);

  const std::string ascii = "ply\nformat ascii 1.0\nelement vertex 9223372036854775807\n" + std::string(kXyzHeader) +
                            "end_header\n1 2 3\n";
  EXPECT_NE(MessageOf(ascii).find("file ends after 1 vertices"), std::string::npos) << MessageOf(ascii);
}

// A NaN colour of a float property was cast to uint8_t (undefined); it now reads as 0, and the
// points are still read in full.
TEST(PlyFuzzRegression, NanColourReadsAsZero) {
  std::string ply = "ply\nformat binary_little_endian 1.0\nelement vertex 2\n" + std::string(kXyzHeader) +
                    "property float red\nproperty float green\nproperty float blue\nend_header\n";
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (const float rgb : {nan, 300.f}) {
    const double xyz[3] = {1, 2, 3};
    ply.append(reinterpret_cast<const char*>(xyz), sizeof(xyz));
    const float c[3] = {rgb, rgb, 7.f};
    ply.append(reinterpret_cast<const char*>(c), sizeof(c));
  }
  std::istringstream in(ply, std::ios::binary);
  const std::vector<PlyPoint> points = ParsePly(in, "cloud.ply");
  ASSERT_EQ(points.size(), 2u);
  EXPECT_EQ(points[0].rgb, (Eigen::Matrix<uint8_t, 3, 1>(0, 0, 7)));
  EXPECT_EQ(points[1].rgb, (Eigen::Matrix<uint8_t, 3, 1>(255, 255, 7)));
  EXPECT_EQ(points[1].xyz, Eigen::Vector3d(1, 2, 3));
}

}  // namespace
}  // namespace psfm
