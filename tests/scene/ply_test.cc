#include "scene/ply.h"

#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "core/check.h"

namespace psfm {
namespace {
namespace fs = std::filesystem;

fs::path TempFile(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("psfm_ply_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir / name;
}

std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<PlyPoint> Points() {
  std::vector<PlyPoint> pts(3);
  pts[0].xyz = Eigen::Vector3d(1.5, -2.25, 1.0 / 3.0);
  pts[0].rgb << 255, 0, 7;
  pts[1].xyz = Eigen::Vector3d(1e6, 0, -1e-9);
  pts[1].rgb << 1, 2, 3;
  pts[2].xyz = Eigen::Vector3d(0.1, 0.2, 0.3);
  return pts;
}

const char kHeader[] =
    "element vertex 3\nproperty double x\nproperty double y\nproperty double z\n"
    "property uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n";

TEST(WritePly, BinaryHeaderAndLayout) {
  const fs::path f = TempFile("b.ply");
  WritePly(Points(), f.string());
  const std::string s = Slurp(f);
  ASSERT_EQ(s.rfind("ply\nformat binary_little_endian 1.0\n", 0), 0u);
  const size_t body = s.find("end_header\n") + 11;
  EXPECT_NE(s.find(kHeader), std::string::npos);
  ASSERT_EQ(s.size() - body, 3u * 27);
  double x;
  std::memcpy(&x, s.data() + body, 8);
  EXPECT_EQ(x, 1.5);
  std::memcpy(&x, s.data() + body + 27 + 8, 8);
  EXPECT_EQ(x, 0.0);
  EXPECT_EQ(static_cast<uint8_t>(s[body + 24]), 255);
  EXPECT_EQ(static_cast<uint8_t>(s[body + 26]), 7);
}

TEST(WritePly, AsciiContent) {
  const fs::path f = TempFile("a.ply");
  WritePly(Points(), f.string(), PlyFormat::kAscii);
  const std::string s = Slurp(f);
  ASSERT_EQ(s.rfind("ply\nformat ascii 1.0\n", 0), 0u);
  EXPECT_NE(s.find(std::string(kHeader) + "1.5 -2.25 0.33333333333333331 255 0 7\n1000000 0 -1.0000000000000001e-09 1 2 3\n"),
            std::string::npos);
}

TEST(ReadPly, RoundTripsBothFormats) {
  for (PlyFormat fmt : {PlyFormat::kBinaryLittleEndian, PlyFormat::kAscii}) {
    const fs::path f = TempFile("rt.ply");
    WritePly(Points(), f.string(), fmt);
    const auto back = ReadPly(f.string());
    ASSERT_EQ(back.size(), 3u);
    for (size_t i = 0; i < 3; ++i) {
      EXPECT_EQ(back[i].xyz, Points()[i].xyz);
      EXPECT_EQ(back[i].rgb, Points()[i].rgb);
    }
  }
}

TEST(WritePly, FromReconstructionInIdOrder) {
  Reconstruction rec;
  rec.points3D[9].xyz = Eigen::Vector3d(9, 9, 9);
  rec.points3D[2].xyz = Eigen::Vector3d(2, 2, 2);
  rec.points3D[2].color << 10, 20, 30;
  const fs::path f = TempFile("rec.ply");
  WritePly(rec, f.string());
  const auto back = ReadPly(f.string());
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[0].xyz, Eigen::Vector3d(2, 2, 2));
  EXPECT_EQ(back[0].rgb[1], 20);
  EXPECT_EQ(back[1].xyz, Eigen::Vector3d(9, 9, 9));
}

TEST(ReadPly, MalformedInputNamesFile) {
  const fs::path f = TempFile("bad.ply");
  std::ofstream(f) << "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\n"
                      "end_header\n1 2 3\n4 5\n";
  try {
    ReadPly(f.string());
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.ply:9"), std::string::npos) << e.what();
  }
  std::ofstream(f) << "nope\n";
  EXPECT_THROW(ReadPly(f.string()), InputError);
  EXPECT_THROW(WritePly(Points(), "/nonexistent/dir/x.ply"), InputError);
}

}  // namespace
}  // namespace psfm
