#include "features/image_reader.h"

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "core/check.h"
#include "testing/features_images.h"

namespace psfm {
namespace {

using testing::FeaturesTempDir;

TEST(ReadGrayImage, PngRoundTripExact) {
  FeaturesTempDir dir;
  const GrayImage image = testing::MakeTexturedImage(64, 48, 1);
  ASSERT_TRUE(testing::WriteGrayImage(dir.File("a.png"), image));
  const auto read = ReadGrayImage(dir.File("a.png"));
  ASSERT_TRUE(read.has_value());
  EXPECT_EQ(read->width, 64);
  EXPECT_EQ(read->height, 48);
  EXPECT_EQ(read->pixels, image.pixels);
}

TEST(ReadGrayImage, BadFilesFailWithReason) {
  FeaturesTempDir dir;
  std::string error;
  EXPECT_FALSE(ReadGrayImage(dir.File("missing.png"), &error).has_value());
  EXPECT_FALSE(error.empty());
  std::ofstream(dir.File("text.jpg")) << "hello";
  EXPECT_FALSE(ReadGrayImage(dir.File("text.jpg")).has_value());
  ASSERT_TRUE(testing::WriteGrayImage(dir.File("t.jpg"), testing::MakeTexturedImage(200, 100, 2)));
  EXPECT_FALSE(IsTruncatedJpeg(dir.File("t.jpg")));
  EXPECT_TRUE(ReadGrayImage(dir.File("t.jpg")).has_value());
  std::filesystem::resize_file(dir.File("t.jpg"), std::filesystem::file_size(dir.File("t.jpg")) - 100);
  EXPECT_TRUE(IsTruncatedJpeg(dir.File("t.jpg")));
  error.clear();
  EXPECT_FALSE(ReadGrayImage(dir.File("t.jpg"), &error).has_value());
  EXPECT_NE(error.find("truncated"), std::string::npos);
  ASSERT_TRUE(testing::WriteGrayImage(dir.File("p.png"), testing::MakeTexturedImage(200, 100, 3)));
  std::filesystem::resize_file(dir.File("p.png"), std::filesystem::file_size(dir.File("p.png")) / 2);
  EXPECT_FALSE(ReadGrayImage(dir.File("p.png")).has_value());
}

TEST(ReadCamerasText, ParsesColmapModels) {
  FeaturesTempDir dir;
  std::ofstream(dir.File("cameras.txt")) << "# Camera list\n"
                                            "# CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n"
                                            "1 PINHOLE 4000 3000 3500 3501 2000 1500\n"
                                            "\n"
                                            "3 SIMPLE_RADIAL 640 480 500 320 240 0.01\r\n";
  const auto cameras = ReadCamerasText(dir.File("cameras.txt"));
  ASSERT_EQ(cameras.size(), 2u);
  EXPECT_EQ(cameras[0].camera_id, 1u);
  EXPECT_EQ(cameras[0].fy(), 3501);
  EXPECT_EQ(cameras[0].cx(), 2000);
  EXPECT_EQ(cameras[1].camera_id, 3u);
  EXPECT_EQ(cameras[1].width, 640);
  EXPECT_EQ(cameras[1].fx(), 500);
  EXPECT_EQ(cameras[1].params[kK1], 0.01);
}

TEST(ReadCamerasText, ErrorsNameFileAndLine) {
  FeaturesTempDir dir;
  auto expect_error = [&](const std::string& content, const std::string& needle) {
    const std::string path = dir.File("c.txt");
    std::ofstream(path) << content;
    try {
      ReadCamerasText(path);
      FAIL() << "no error for: " << content;
    } catch (const InputError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(path), std::string::npos) << what;
      EXPECT_NE(what.find(needle), std::string::npos) << what;
    }
  };
  expect_error("# c\n1 PINHOLE 10 10 1 1 5\n", ":2:");          // too few parameters
  expect_error("1 FANCY 10 10 1 1 5 5\n", "FANCY");              // unknown model
  expect_error("1 PINHOLE 10 10 1 x 5 5\n", "\"x\"");            // not a number
  expect_error("1 PINHOLE 10 10 1 1 5 5\n1 PINHOLE 10 10 1 1 5 5\n", "duplicate");
  expect_error("# nothing\n", "no camera");
  expect_error("1 PINHOLE ten 10\n", ":1:");
  EXPECT_THROW(ReadCamerasText(dir.File("missing.txt")), InputError);
}

// Parameters no real camera has are refused with the reason (they used to run and "succeed").
TEST(ReadCamerasText, RejectsUnphysicalParameters) {
  FeaturesTempDir dir;
  auto error_of = [&](const std::string& line) -> std::string {
    const std::string path = dir.File("c.txt");
    std::ofstream(path) << "# c\n" << line << "\n";
    try {
      ReadCamerasText(path);
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  };
  const std::string path = dir.File("c.txt");
  std::string e = error_of("1 PINHOLE 4000 3000 3500 3500 9000 1500");
  EXPECT_NE(e.find(path + ":2:"), std::string::npos) << e;
  EXPECT_NE(e.find("principal point (9000, 1500) is outside the 4000x3000 image"), std::string::npos) << e;
  e = error_of("1 PINHOLE 4000 3000 3500 3500 2000 -10");
  EXPECT_NE(e.find("principal point"), std::string::npos) << e;
  e = error_of("1 SIMPLE_RADIAL 4000 3000 3500 2000 1500 5");
  EXPECT_NE(e.find("k1 = 5"), std::string::npos) << e;
  EXPECT_NE(e.find("not physical"), std::string::npos) << e;
  e = error_of("1 RADIAL 4000 3000 3500 2000 1500 -2 0");  // folds over inside the image
  EXPECT_NE(e.find("folds"), std::string::npos) << e;
  e = error_of("1 OPENCV 4000 3000 3500 3500 2000 1500 0 0 0.5 0");
  EXPECT_NE(e.find("tangential"), std::string::npos) << e;
  e = error_of("1 PINHOLE 4000 3000 3500 350 2000 1500");
  EXPECT_NE(e.find("fy / fx"), std::string::npos) << e;
  // Real lenses pass: a DJI-like wide angle and a strong barrel distortion.
  EXPECT_EQ(error_of("1 OPENCV 4000 3000 2900 2900 1990 1510 -0.27 0.11 0.001 -0.0005"), "");
  EXPECT_EQ(error_of("1 RADIAL 4000 3000 2000 2000 1500 -0.3 0.1"), "");
}

TEST(CenteredPinholeCamera, CentreInPixelCentreConvention) {
  const Camera c = CenteredPinholeCamera(100, 50, 120);
  EXPECT_EQ(c.cx(), 49.5);
  EXPECT_EQ(c.cy(), 24.5);
  EXPECT_EQ(c.fy(), 120);
  EXPECT_EQ(DefaultFocalLengthPx(100, 50), 120);
}

}  // namespace
}  // namespace psfm
