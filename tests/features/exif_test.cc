#include "features/exif.h"

#include <fstream>

#include <gtest/gtest.h>

#include "testing/features_images.h"

namespace psfm {
namespace {

using testing::FeaturesTempDir;

TEST(ImageExif, WriteReadRoundTrip) {
  FeaturesTempDir dir;
  const std::string path = dir.File("a.jpg");
  ASSERT_TRUE(testing::WriteGrayImage(path, testing::MakeTexturedImage(64, 48, 1)));
  EXPECT_FALSE(ReadImageExif(path).gps.has_value());
  ImageExif exif;
  exif.focal_length_mm = 8.8;
  exif.focal_plane_px_per_mm = 400.0;
  exif.focal_plane_reference_width_px = 5472;
  exif.focal_length_35mm = 24;
  exif.gps = Eigen::Vector3d(-33.865143, 151.2099, -12.5);
  ASSERT_TRUE(WriteImageExif(path, exif));
  const ImageExif read = ReadImageExif(path);
  ASSERT_TRUE(read.focal_length_mm && read.focal_plane_px_per_mm && read.focal_length_35mm && read.gps);
  EXPECT_NEAR(*read.focal_length_mm, 8.8, 1e-9);
  EXPECT_NEAR(*read.focal_plane_px_per_mm, 400.0, 1e-9);
  EXPECT_EQ(read.focal_plane_reference_width_px, 5472);
  EXPECT_EQ(*read.focal_length_35mm, 24);
  EXPECT_NEAR(read.gps->x(), -33.865143, 1e-7);  // 1e-5 arc-second resolution
  EXPECT_NEAR(read.gps->y(), 151.2099, 1e-7);
  EXPECT_NEAR(read.gps->z(), -12.5, 1e-9);
}

TEST(ImageExif, NonImageGivesEmpty) {
  FeaturesTempDir dir;
  std::ofstream(dir.File("x.jpg")) << "garbage";
  const ImageExif exif = ReadImageExif(dir.File("x.jpg"));
  EXPECT_FALSE(exif.focal_length_mm.has_value());
  EXPECT_FALSE(exif.gps.has_value());
  EXPECT_FALSE(WriteImageExif(dir.File("missing.jpg"), ImageExif()));
}

TEST(FocalLengthPxFromExif, FocalPlaneThen35mmThenNone) {
  ImageExif exif;
  EXPECT_FALSE(FocalLengthPxFromExif(exif, 4000, 3000).has_value());
  exif.focal_length_35mm = 36;
  EXPECT_DOUBLE_EQ(*FocalLengthPxFromExif(exif, 4000, 3000), 4000);
  exif.focal_length_mm = 10;
  exif.focal_plane_px_per_mm = 300;  // 3000 px at the reference width
  EXPECT_DOUBLE_EQ(*FocalLengthPxFromExif(exif, 4000, 3000), 3000);
  exif.focal_plane_reference_width_px = 8000;  // image downscaled by 2 since capture
  EXPECT_DOUBLE_EQ(*FocalLengthPxFromExif(exif, 4000, 3000), 1500);
  exif.focal_length_mm = 0;
  EXPECT_FALSE(FocalLengthPxFromExif(exif, 4000, 3000).has_value());
}

TEST(ImageExif, MakeModelLensRoundTrip) {
  FeaturesTempDir dir;
  const std::string path = dir.File("a.jpg");
  ASSERT_TRUE(testing::WriteGrayImage(path, testing::MakeTexturedImage(64, 48, 2)));
  ImageExif exif;
  exif.make = "DJI";
  exif.model = "FC300S";
  exif.lens_model = "24mm F2.8";
  ASSERT_TRUE(WriteImageExif(path, exif));
  const ImageExif read = ReadImageExif(path);
  EXPECT_EQ(read.make, "DJI");
  EXPECT_EQ(read.model, "FC300S");
  EXPECT_EQ(read.lens_model, "24mm F2.8");
}

TEST(SensorWidthMm, TableByMakeAndModel) {
  EXPECT_DOUBLE_EQ(*SensorWidthMm("DJI", "FC300S"), 6.17);
  EXPECT_DOUBLE_EQ(*SensorWidthMm(" dji ", "fc6310"), 13.2);
  EXPECT_DOUBLE_EQ(*SensorWidthMm("Hasselblad", "L1D-20c"), 13.2);
  EXPECT_DOUBLE_EQ(*SensorWidthMm("Canon", "Canon PowerShot A3300 IS"), 6.17);
  EXPECT_DOUBLE_EQ(*SensorWidthMm("SONY", "DSC-RX100M3"), 13.2);
  EXPECT_FALSE(SensorWidthMm("DJI", "FC9999").has_value());
  EXPECT_FALSE(SensorWidthMm("", "FC300S").has_value());
  EXPECT_FALSE(SensorWidthMm("Sony", "FC300S").has_value());
}

TEST(FocalPriorFromExif, TableThenFocalPlaneThen35mmThenDefault) {
  ImageExif exif;
  FocalPrior p = FocalPriorFromExif(exif, 4000, 2250);
  EXPECT_EQ(p.source, FocalSource::kDefault);
  EXPECT_DOUBLE_EQ(p.focal_px, 1.2 * 4000);
  exif.focal_length_35mm = 20;
  p = FocalPriorFromExif(exif, 4000, 2250);
  EXPECT_EQ(p.source, FocalSource::k35mm);
  EXPECT_DOUBLE_EQ(p.focal_px, 20.0 / 36 * 4000);
  exif.focal_length_mm = 3.61;
  exif.focal_plane_px_per_mm = 600;
  p = FocalPriorFromExif(exif, 4000, 2250);
  EXPECT_EQ(p.source, FocalSource::kFocalPlane);
  EXPECT_DOUBLE_EQ(p.focal_px, 3.61 * 600);
  exif.make = "DJI";
  exif.model = "FC300S";  // Phantom 3: 1/2.3" sensor, 6.17 mm wide
  p = FocalPriorFromExif(exif, 4000, 2250);
  EXPECT_EQ(p.source, FocalSource::kSensorTable);
  EXPECT_DOUBLE_EQ(p.focal_px, 3.61 / 6.17 * 4000);
  EXPECT_DOUBLE_EQ(FocalPriorFromExif(exif, 2000, 1125).focal_px, 3.61 / 6.17 * 2000);  // resized copy
}

}  // namespace
}  // namespace psfm
