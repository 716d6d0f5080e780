#include "features/shard_io.h"

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "core/check.h"
#include "testing/features_images.h"

namespace psfm {
namespace {

using testing::FeaturesTempDir;

DescribedImage HandMadeImage() {
  DescribedImage image;
  image.name = "flight 2/DJI_0001.JPG";
  image.ok = true;
  image.width = 4000;
  image.height = 3000;
  image.exif.model = "FC6310";
  image.exif.focal_length_35mm = 24;
  image.features.keypoints = {{1.5f, 2.25f, 3.0f, 0.5f}, {3999.0f, 0.0f, 1.0f, -3.0f}};
  image.features.descriptors = Descriptors::Zero(2, 128);
  for (int c = 0; c < 128; ++c) {
    image.features.descriptors(0, c) = static_cast<uint8_t>(c);
    image.features.descriptors(1, c) = static_cast<uint8_t>(255 - c);
  }
  return image;
}

TEST(ExtractionShard, RoundTripKeepsEveryFieldExactly) {
  FeaturesTempDir dir;
  const DescribedImage image = HandMadeImage();
  WriteExtractionShard(dir.File("e.shard"), {image}, {12.5, 1u << 30});
  ShardInfo info;
  const std::vector<DescribedImage> read = ReadExtractionShard(dir.File("e.shard"), &info);
  EXPECT_EQ(info.seconds, 12.5);
  EXPECT_EQ(info.peak_memory_bytes, 1u << 30);
  ASSERT_EQ(read.size(), 1u);
  EXPECT_EQ(read[0].name, image.name);
  EXPECT_TRUE(read[0].ok);
  EXPECT_EQ(read[0].width, 4000);
  EXPECT_EQ(read[0].height, 3000);
  EXPECT_EQ(read[0].exif.model, "FC6310");
  EXPECT_EQ(read[0].exif.focal_length_35mm, 24.0);
  EXPECT_FALSE(read[0].exif.gps.has_value());
  ASSERT_EQ(read[0].features.keypoints.size(), 2u);
  EXPECT_EQ(read[0].features.keypoints[0].y, 2.25f);
  EXPECT_EQ(read[0].features.keypoints[1].orientation, -3.0f);
  EXPECT_EQ(read[0].features.descriptors, image.features.descriptors);
  // Only the renamed file exists: no temporary file is left beside it.
  size_t files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir.path())) files += e.is_regular_file();
  EXPECT_EQ(files, 1u);
}

TEST(ExtractionShard, EmptyShardAndEveryTruncationAreDistinguished) {
  FeaturesTempDir dir;
  WriteExtractionShard(dir.File("empty.shard"), {}, {});
  EXPECT_TRUE(ReadExtractionShard(dir.File("empty.shard")).empty());
  WriteExtractionShard(dir.File("e.shard"), {HandMadeImage()}, {});
  const auto size = std::filesystem::file_size(dir.File("e.shard"));
  // A shard cut anywhere (even just before its end mark) is an error, never a short shard.
  for (uintmax_t cut : {uintmax_t{1}, uintmax_t{4}, size / 2, size - 1}) {
    std::filesystem::copy_file(dir.File("e.shard"), dir.File("cut.shard"),
                               std::filesystem::copy_options::overwrite_existing);
    std::filesystem::resize_file(dir.File("cut.shard"), size - cut);
    EXPECT_THROW(ReadExtractionShard(dir.File("cut.shard")), InputError) << "cut " << cut;
  }
  EXPECT_THROW(ReadMatchShard(dir.File("e.shard")), InputError);
}

TEST(MatchShard, RoundTripOfHandMadePairs) {
  FeaturesTempDir dir;
  VerifiedPair p;
  p.id1 = 3;
  p.id2 = 9;
  p.matched = false;
  p.matches = {{0, 5}, {7, 2}};
  p.geometry.config = TwoViewConfig::kCalibrated;
  p.geometry.inliers = {{7, 2}};
  p.geometry.E << 0, -1, 0, 1, 0, 0, 0, 0, 0;
  WriteMatchShard(dir.File("m.shard"), {p}, {0.25, 7});
  const std::vector<VerifiedPair> read = ReadMatchShard(dir.File("m.shard"));
  ASSERT_EQ(read.size(), 1u);
  EXPECT_EQ(read[0].id1, 3u);
  EXPECT_EQ(read[0].id2, 9u);
  EXPECT_FALSE(read[0].matched);
  EXPECT_EQ(read[0].matches, p.matches);
  EXPECT_EQ(read[0].geometry.config, TwoViewConfig::kCalibrated);
  EXPECT_EQ(read[0].geometry.inliers, p.geometry.inliers);
  EXPECT_EQ(read[0].geometry.E, p.geometry.E);
}

TEST(ShardWrite, UnwritableFolderIsAnInputErrorNamingThePath) {
  FeaturesTempDir dir;
  std::ofstream(dir.File("file")) << "x";
  try {
    WriteMatchShard(dir.File("file") + "/m.shard", {}, {});
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("m.shard"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace psfm
