#include "features/extraction.h"

#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <set>

#include <gtest/gtest.h>

#include "core/check.h"
#include "features/exif.h"
#include "testing/features_images.h"

namespace psfm {
namespace {

using testing::FeaturesTempDir;

SiftOptions SmallSift() {
  SiftOptions sift;
  sift.max_num_features = 300;
  sift.max_num_orientations = 0;  // exactly 300 descriptors per image
  return sift;
}

// Folder with two good images (one PNG in a subfolder, one JPEG with EXIF), a file of random
// bytes named like a JPEG, a truncated JPEG and a text file.
void MakeFolder(const FeaturesTempDir& dir) {
  std::filesystem::create_directories(dir.File("images/sub"));
  ASSERT_TRUE(testing::WriteGrayImage(dir.File("images/sub/a.png"), testing::MakeTexturedImage(320, 240, 21)));
  ASSERT_TRUE(testing::WriteGrayImage(dir.File("images/b.jpg"), testing::MakeTexturedImage(320, 240, 22)));
  ImageExif exif;
  exif.focal_length_35mm = 24;
  exif.gps = Eigen::Vector3d(46.25, -6.5, 410.0);
  ASSERT_TRUE(WriteImageExif(dir.File("images/b.jpg"), exif));
  {
    std::ofstream junk(dir.File("images/c.jpg"), std::ios::binary);
    for (int i = 0; i < 5000; ++i) junk.put(static_cast<char>((i * 7919) & 0xFF));
  }
  ASSERT_TRUE(testing::WriteGrayImage(dir.File("images/d.jpg"), testing::MakeTexturedImage(320, 240, 23)));
  std::filesystem::resize_file(dir.File("images/d.jpg"), std::filesystem::file_size(dir.File("images/d.jpg")) / 2);
  std::ofstream(dir.File("images/notes.txt")) << "not an image\n";
}

TEST(ExtractFeatures, SkipsBadFilesReportsThemAndResumes) {
  FeaturesTempDir dir;
  MakeFolder(dir);
  Database db(dir.File("db.db"));
  ExtractionOptions options;
  options.sift = SmallSift();
  options.num_threads = 2;
  size_t last_done = 0;
  const ExtractionSummary s = ExtractFeatures(dir.File("images"), &db, options,
                                              [&](const std::string&, size_t done, size_t) { last_done = done; });
  EXPECT_EQ(s.num_files, 5u);
  EXPECT_EQ(s.num_extracted, 2u);
  EXPECT_EQ(last_done, 5u);
  ASSERT_EQ(s.failed.size(), 3u);
  EXPECT_EQ(s.failed[0].first, "c.jpg");
  EXPECT_EQ(s.failed[1].first, "d.jpg");
  EXPECT_NE(s.failed[1].second.find("truncated"), std::string::npos);
  EXPECT_EQ(s.failed[2].first, "notes.txt");
  // Name order: b.jpg before sub/a.png.
  const auto images = db.ReadAllImages();
  ASSERT_EQ(images.size(), 2u);
  EXPECT_EQ(images[0].name, "b.jpg");
  EXPECT_EQ(images[1].name, "sub/a.png");
  EXPECT_EQ(db.NumKeypoints(images[0].image_id), 300u);
  EXPECT_EQ(db.ReadDescriptors(images[1].image_id).rows(), 300);
  // b.jpg: EXIF 24 mm equivalent -> 24 / 36 * 320 px, prior; GPS stored.
  EXPECT_NEAR(images[0].gps_prior.x(), 46.25, 1e-6);
  EXPECT_NEAR(images[0].gps_prior.y(), -6.5, 1e-6);
  EXPECT_NEAR(images[0].gps_prior.z(), 410.0, 1e-6);
  const Camera cb = *db.ReadCamera(images[0].camera_id);
  EXPECT_NEAR(cb.fx(), 24.0 / 36.0 * 320, 1e-9);
  EXPECT_TRUE(db.ReadCameraPriorFocalLength(cb.camera_id));
  // a.png: no EXIF -> 1.2 * 320, not a prior; its own camera (different focal).
  const Camera ca = *db.ReadCamera(images[1].camera_id);
  EXPECT_NE(ca.camera_id, cb.camera_id);
  EXPECT_NEAR(ca.fx(), 1.2 * 320, 1e-9);
  EXPECT_NEAR(ca.cx(), 159.5, 1e-12);
  EXPECT_FALSE(db.ReadCameraPriorFocalLength(ca.camera_id));
  EXPECT_FALSE(images[1].HasGpsPrior());
  // The default focal is warned about, once per camera.
  ASSERT_EQ(s.warnings.size(), 1u);
  EXPECT_NE(s.warnings[0].find("default 1.2 x max side"), std::string::npos);

  // Second run: nothing new; the bad files are reported again, the cameras reused.
  const ExtractionSummary again = ExtractFeatures(dir.File("images"), &db, options);
  EXPECT_EQ(again.num_already_done, 2u);
  EXPECT_EQ(again.num_extracted, 0u);
  EXPECT_EQ(again.failed.size(), 3u);
  EXPECT_EQ(db.NumImages(), 2u);
  EXPECT_EQ(db.NumCameras(), 2u);
}

// The Slurm executor's split: images described in slices on their own, then written in name
// order, give the database of ExtractFeatures (ids, cameras, GPS, features, the failures).
// The two databases hold the same images (ids, names, cameras, GPS priors) and features.
void ExpectSameImagesAndFeatures(Database& x, Database& y, size_t num_images) {
  const auto a = x.ReadAllImages(), b = y.ReadAllImages();
  ASSERT_EQ(a.size(), num_images);
  ASSERT_EQ(b.size(), num_images);
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].image_id, b[i].image_id);
    EXPECT_EQ(a[i].name, b[i].name);
    EXPECT_EQ(a[i].camera_id, b[i].camera_id);
    EXPECT_EQ(a[i].HasGpsPrior(), b[i].HasGpsPrior());
    EXPECT_EQ(x.ReadDescriptors(a[i].image_id), y.ReadDescriptors(b[i].image_id));
    const auto ka = x.ReadKeypoints(a[i].image_id), kb = y.ReadKeypoints(b[i].image_id);
    ASSERT_EQ(ka.size(), kb.size());
    for (size_t k = 0; k < ka.size(); ++k)
      ASSERT_TRUE(ka[k].x == kb[k].x && ka[k].y == kb[k].y && ka[k].scale == kb[k].scale) << i << " " << k;
  }
}

TEST(ExtractFeatures, DescribedSlicesWrittenInOrderGiveTheSameDatabase) {
  FeaturesTempDir dir;
  MakeFolder(dir);
  ExtractionOptions options;
  options.sift = SmallSift();
  options.num_threads = 2;
  Database direct(dir.File("direct.db")), sliced(dir.File("sliced.db"));
  const ExtractionSummary d = ExtractFeatures(dir.File("images"), &direct, options);
  const std::vector<std::string> names = ListImageFiles(dir.File("images"));
  ASSERT_EQ(names.size(), 5u);
  ExtractionWriter writer(&sliced, options);
  ExtractionSummary s;
  for (const auto& [begin, end] : {std::pair<size_t, size_t>{0, 2}, {2, 5}}) {
    std::vector<DescribedImage> images = DescribeImages(
        dir.File("images"), std::vector<std::string>(names.begin() + begin, names.begin() + end), options);
    for (DescribedImage& image : images) writer.Write(image, &s);
  }
  EXPECT_EQ(s.num_extracted, d.num_extracted);
  EXPECT_EQ(s.failed, d.failed);
  EXPECT_EQ(s.warnings, d.warnings);
  ExpectSameImagesAndFeatures(direct, sliced, 2);
  for (const ImageRecord& image : direct.ReadAllImages()) EXPECT_EQ(direct.ReadKeypoints(image.image_id).size(), 300u);
  for (const Camera& c : direct.ReadAllCameras()) EXPECT_EQ(sliced.ReadCamera(c.camera_id)->params, c.params);
  // Written again (a resumed gather): counted as done, nothing added.
  std::vector<DescribedImage> again = DescribeImages(dir.File("images"), {"b.jpg"}, options);
  ExtractionSummary r;
  writer.Write(again[0], &r);
  EXPECT_EQ(r.num_already_done, 1u);
  EXPECT_EQ(sliced.NumImages(), 2u);
}

// Results are written in name order as they finish, whatever the number of workers: the same
// database for 1 and 3 threads, images of several sizes (the buffer cache meets new sizes).
TEST(ExtractFeatures, SameDatabaseForAnyThreadCount) {
  FeaturesTempDir dir;
  std::filesystem::create_directories(dir.File("images"));
  for (int i = 0; i < 9; ++i) {
    const int w = 240 + 40 * (i % 3);
    ASSERT_TRUE(testing::WriteGrayImage(dir.File("images/" + std::to_string(i) + ".png"),
                                        testing::MakeTexturedImage(w, w * 3 / 4, 30 + i)));
  }
  std::ofstream(dir.File("images/5_junk.jpg")) << "not an image\n";
  ExtractionOptions options;
  options.sift = SmallSift();
  std::vector<std::unique_ptr<Database>> dbs;
  std::vector<ExtractionSummary> summaries;
  for (int threads : {1, 3}) {
    options.num_threads = threads;
    dbs.push_back(std::make_unique<Database>(dir.File("t" + std::to_string(threads) + ".db")));
    summaries.push_back(ExtractFeatures(dir.File("images"), dbs.back().get(), options));
  }
  EXPECT_EQ(summaries[0].num_extracted, 9u);
  EXPECT_EQ(summaries[1].num_extracted, 9u);
  EXPECT_EQ(summaries[0].failed, summaries[1].failed);
  ASSERT_EQ(summaries[1].failed.size(), 1u);
  ExpectSameImagesAndFeatures(*dbs[0], *dbs[1], 9);
}

// Same size and EXIF focal, different camera bodies or lenses: never one camera; same body,
// lens and size: one camera.
TEST(ExtractFeatures, OneCameraPerMakeModelLensAndSize) {
  FeaturesTempDir dir;
  std::filesystem::create_directories(dir.File("images"));
  const struct {
    const char* name;
    const char* make;
    const char* model;
    const char* lens;
    int width;
  } files[] = {{"a.jpg", "DJI", "FC330", "", 320},       {"b.jpg", "DJI", "FC330", "", 320},
               {"c.jpg", "DJI", "FC300S", "", 320},      {"d.jpg", "Sony", "ILCE-6000", "E 16mm", 320},
               {"e.jpg", "Sony", "ILCE-6000", "E 20mm", 320}, {"f.jpg", "DJI", "FC330", "", 288}};
  for (const auto& f : files) {
    ASSERT_TRUE(testing::WriteGrayImage(dir.File(std::string("images/") + f.name),
                                        testing::MakeTexturedImage(f.width, 240, 30)));
    ImageExif exif;
    exif.make = f.make;
    exif.model = f.model;
    exif.lens_model = f.lens;
    exif.focal_length_35mm = 24;  // the same focal for all: only the grouping separates them
    ASSERT_TRUE(WriteImageExif(dir.File(std::string("images/") + f.name), exif));
  }
  Database db(dir.File("db.db"));
  ExtractionOptions options;
  options.sift = SmallSift();
  const ExtractionSummary s = ExtractFeatures(dir.File("images"), &db, options);
  ASSERT_EQ(s.num_extracted, 6u);
  EXPECT_TRUE(s.warnings.empty());
  std::map<std::string, camera_t> camera_of;
  for (const auto& image : db.ReadAllImages()) camera_of[image.name] = image.camera_id;
  EXPECT_EQ(camera_of["a.jpg"], camera_of["b.jpg"]);
  std::set<camera_t> distinct;
  for (const char* n : {"a.jpg", "c.jpg", "d.jpg", "e.jpg", "f.jpg"}) distinct.insert(camera_of[n]);
  EXPECT_EQ(distinct.size(), 5u);
  EXPECT_EQ(db.NumCameras(), 5u);
  EXPECT_EQ(db.ReadCamera(camera_of["f.jpg"])->width, 288);
}

TEST(ExtractFeatures, CameraFileGivesTheCamera) {
  FeaturesTempDir dir;
  std::filesystem::create_directories(dir.File("images"));
  for (int i = 0; i < 2; ++i)
    ASSERT_TRUE(testing::WriteGrayImage(dir.File("images/" + std::to_string(i) + ".png"),
                                        testing::MakeTexturedImage(200, 150, 30 + i)));
  ASSERT_TRUE(testing::WriteGrayImage(dir.File("images/big.png"), testing::MakeTexturedImage(240, 150, 40)));
  std::ofstream(dir.File("cameras.txt")) << "# one camera\n7 OPENCV 200 150 180 181 99.5 74.5 -0.1 0.01 0 0\n";
  Database db(dir.File("db.db"));
  ExtractionOptions options;
  options.sift = SmallSift();
  options.camera_file = dir.File("cameras.txt");
  const ExtractionSummary s = ExtractFeatures(dir.File("images"), &db, options);
  EXPECT_EQ(s.num_extracted, 2u);
  ASSERT_EQ(s.failed.size(), 1u);  // big.png has another size than the only camera
  EXPECT_EQ(s.failed[0].first, "big.png");
  EXPECT_EQ(s.num_cameras_created, 1u);
  const auto cameras = db.ReadAllCameras();
  ASSERT_EQ(cameras.size(), 1u);
  EXPECT_EQ(cameras[0].fy(), 181);
  EXPECT_EQ(cameras[0].params[kK1], -0.1);
  for (const auto& image : db.ReadAllImages()) EXPECT_EQ(image.camera_id, cameras[0].camera_id);
}

TEST(ExtractFeatures, EmptyOrMissingFolderIsInputError) {
  FeaturesTempDir dir;
  std::filesystem::create_directories(dir.File("empty"));
  Database db(dir.File("db.db"));
  EXPECT_THROW(ExtractFeatures(dir.File("empty"), &db, ExtractionOptions()), InputError);
  EXPECT_THROW(ExtractFeatures(dir.File("missing"), &db, ExtractionOptions()), InputError);
}

TEST(ListImageFiles, RecursiveSortedWithoutHiddenFiles) {
  FeaturesTempDir dir;
  std::filesystem::create_directories(dir.File("x/.hidden"));
  std::filesystem::create_directories(dir.File("x/b"));
  std::ofstream(dir.File("x/b/2.jpg")) << "";
  std::ofstream(dir.File("x/1.jpg")) << "";
  std::ofstream(dir.File("x/.DS_Store")) << "";
  std::ofstream(dir.File("x/.hidden/3.jpg")) << "";
  EXPECT_EQ(ListImageFiles(dir.File("x")), (std::vector<std::string>{"1.jpg", "b/2.jpg"}));
}

// Images in a symbolically linked folder (and a linked file) are listed under the link's name;
// a link back to an enclosing folder is not followed (no endless recursion).
TEST(ListImageFiles, FollowsSymlinksButNotLoops) {
  FeaturesTempDir dir;
  namespace fs = std::filesystem;
  fs::create_directories(dir.File("elsewhere/flight2"));
  std::ofstream(dir.File("elsewhere/flight2/3.jpg")) << "";
  std::ofstream(dir.File("elsewhere/4.jpg")) << "";
  fs::create_directories(dir.File("x/b"));
  std::ofstream(dir.File("x/1.jpg")) << "";
  fs::create_directory_symlink(dir.File("elsewhere/flight2"), dir.File("x/flight2"));
  fs::create_symlink(dir.File("elsewhere/4.jpg"), dir.File("x/b/4.jpg"));
  fs::create_directory_symlink(dir.File("x"), dir.File("x/b/loop"));
  fs::create_symlink(dir.File("missing"), dir.File("x/dangling"));
  EXPECT_EQ(ListImageFiles(dir.File("x")), (std::vector<std::string>{"1.jpg", "b/4.jpg", "flight2/3.jpg"}));
  EXPECT_EQ(ListImageFiles(dir.File("x") + "/"), ListImageFiles(dir.File("x")));
}

// A 1x1 image and a blank one are left out with a reason naming what is wrong, never written
// to the database as images without features.
TEST(ExtractFeatures, TinyAndFeaturelessImagesAreSkippedWithReason) {
  FeaturesTempDir dir;
  std::filesystem::create_directories(dir.File("images"));
  ASSERT_TRUE(testing::WriteGrayImage(dir.File("images/good.png"), testing::MakeTexturedImage(200, 150, 50)));
  GrayImage tiny;
  tiny.width = tiny.height = 1;
  tiny.pixels = {128};
  ASSERT_TRUE(testing::WriteGrayImage(dir.File("images/tiny.png"), tiny));
  GrayImage blank;
  blank.width = 200;
  blank.height = 150;
  blank.pixels.assign(200 * 150, 90);
  ASSERT_TRUE(testing::WriteGrayImage(dir.File("images/blank.png"), blank));
  Database db(dir.File("db.db"));
  ExtractionOptions options;
  options.sift = SmallSift();
  const ExtractionSummary s = ExtractFeatures(dir.File("images"), &db, options);
  EXPECT_EQ(s.num_extracted, 1u);
  ASSERT_EQ(s.failed.size(), 2u);
  EXPECT_EQ(s.failed[0].first, "blank.png");
  EXPECT_NE(s.failed[0].second.find("0 features"), std::string::npos) << s.failed[0].second;
  EXPECT_NE(s.failed[0].second.find("featureless"), std::string::npos) << s.failed[0].second;
  EXPECT_EQ(s.failed[1].first, "tiny.png");
  EXPECT_NE(s.failed[1].second.find("1x1 pixels, too small"), std::string::npos) << s.failed[1].second;
  const auto images = db.ReadAllImages();
  ASSERT_EQ(images.size(), 1u);
  EXPECT_EQ(images[0].name, "good.png");
  ExtractionOptions bad = options;
  bad.min_image_side_px = 0;
  EXPECT_THROW(bad.Check(), InputError);
}

}  // namespace
}  // namespace psfm
