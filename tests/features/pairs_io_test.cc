#include "features/pairs_io.h"

#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "core/check.h"
#include "testing/features_images.h"

namespace psfm {
namespace {

TEST(ParseImagePairs, KeepsOrderDropsDuplicates) {
  const std::map<std::string, image_t> ids = {{"a.jpg", 1}, {"b.jpg", 2}, {"c.jpg", 3}};
  std::istringstream in("# pairs\na.jpg b.jpg\n\nc.jpg a.jpg\r\nb.jpg a.jpg\n  b.jpg   c.jpg  \n");
  EXPECT_EQ(ParseImagePairs(in, "list", ids), (ImagePairList{{1, 2}, {3, 1}, {2, 3}}));
}

TEST(ParseImagePairs, ErrorsNameSourceAndLine) {
  const std::map<std::string, image_t> ids = {{"a.jpg", 1}, {"b.jpg", 2}};
  for (const char* text : {"a.jpg b.jpg\na.jpg\n", "a.jpg b.jpg\nx.jpg a.jpg\n", "a.jpg b.jpg c\n",
                                  "b.jpg b.jpg\n"}) {
    std::istringstream in(text);
    try {
      ParseImagePairs(in, "list.txt", ids);
      FAIL() << text;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("list.txt:"), std::string::npos) << e.what();
    }
  }
}

TEST(ImagePairsFile, WriteReadRoundTrip) {
  testing::FeaturesTempDir dir;
  Database db(dir.File("db.db"));
  const camera_t cam = db.WriteCamera(Camera::Pinhole(kInvalidCameraId, 10, 10, 10, 10, 5, 5));
  for (const char* name : {"x/1.jpg", "2.jpg", "3.jpg"}) {
    ImageRecord image;
    image.name = name;
    image.camera_id = cam;
    db.WriteImage(image);
  }
  const ImagePairList pairs = {{1, 2}, {3, 2}, {1, 3}};
  WriteImagePairsFile(dir.File("pairs.txt"), pairs, db);
  std::ifstream in(dir.File("pairs.txt"));
  std::string first;
  std::getline(in, first);
  EXPECT_EQ(first, "x/1.jpg 2.jpg");
  EXPECT_EQ(ReadImagePairsFile(dir.File("pairs.txt"), db), pairs);
  EXPECT_THROW(WriteImagePairsFile(dir.File("bad.txt"), {{1, 7}}, db), InputError);
  EXPECT_THROW(ReadImagePairsFile(dir.File("missing.txt"), db), InputError);
}

}  // namespace
}  // namespace psfm
