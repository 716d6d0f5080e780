#include "retrieval/gps_pairs.h"

#include <filesystem>

#include <gtest/gtest.h>
#include <unistd.h>

#include "core/check.h"

namespace psfm {
namespace {

// Five images on a line at x = 0, 1, 2, 3, 10 m.
std::vector<Eigen::Vector3d> Line() { return {{0, 0, 0}, {1, 0, 0}, {2, 0, 50}, {3, 0, 0}, {10, 0, 0}}; }
const std::vector<image_t> kIds = {1, 2, 3, 4, 5};

TEST(GpsNeighborPairs, NearestNeighboursOnHandMadeLine) {
  GpsPairOptions o;
  o.num_neighbors = 1;
  o.radius_ratio = 0;
  const ImagePairList expected = {{1, 2}, {2, 3}, {3, 4}, {4, 5}};  // 2's tie (1 or 3): the lower index
  EXPECT_EQ(GpsNeighborPairs(kIds, Line(), o), expected);
  // With altitude, image 3 is 50 m up: 3's nearest is 2 (tie with 4), 4's is 2 (2 m; 5 is 7 m).
  o.use_altitude = true;
  const ImagePairList expected3d = {{1, 2}, {2, 3}, {2, 4}, {4, 5}};
  EXPECT_EQ(GpsNeighborPairs(kIds, Line(), o), expected3d);
}

TEST(GpsNeighborPairs, RadiusAddsDenseNeighbours) {
  GpsPairOptions o;
  o.num_neighbors = 1;
  o.max_distance_m = 2.0;
  double radius = 0;
  const ImagePairList expected = {{1, 2}, {1, 3}, {2, 3}, {2, 4}, {3, 4}, {4, 5}};
  EXPECT_EQ(GpsNeighborPairs(kIds, Line(), o, &radius), expected);
  EXPECT_EQ(radius, 2.0);
  // Automatic radius: 1 x the median distance to the nearest (1, 1, 1, 1, 7 -> 1).
  o.max_distance_m = 0;
  o.radius_ratio = 1.0;
  GpsNeighborPairs(kIds, Line(), o, &radius);
  EXPECT_EQ(radius, 1.0);
  o.radius_ratio = 2.5;  // 2.5 m: adds (1, 3), (2, 4)
  EXPECT_EQ(GpsNeighborPairs(kIds, Line(), o, &radius), expected);
  EXPECT_EQ(radius, 2.5);
  // k >= N - 1: every pair.
  o.num_neighbors = 10;
  EXPECT_EQ(GpsNeighborPairs(kIds, Line(), o).size(), 10u);
  EXPECT_TRUE(GpsNeighborPairs({1}, {{0, 0, 0}}, o).empty());
}

TEST(GpsPairOptions, CheckNamesField) {
  GpsPairOptions o;
  o.num_neighbors = 0;
  try {
    o.Check();
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("num_neighbors"), std::string::npos);
  }
  o = GpsPairOptions();
  o.radius_ratio = -1;
  EXPECT_THROW(o.Check(), InputError);
}

TEST(SelectGpsPairs, SkipsImagesWithoutGps) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("psfm_gps_pairs_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  {
    Database db((dir / "db.sqlite").string());
    const camera_t cam = db.WriteCamera(Camera::Pinhole(kInvalidCameraId, 100, 100, 50, 50, 100, 100));
    for (int i = 0; i < 4; ++i) {
      ImageRecord r;
      r.name = "img" + std::to_string(i) + ".jpg";
      r.camera_id = cam;
      if (i != 2) r.gps_prior = Eigen::Vector3d(46.5 + 1e-4 * i, 6.6, 400);  // ~11 m apart
      db.WriteImage(r);
    }
    GpsPairOptions o;
    o.num_neighbors = 1;
    o.radius_ratio = 0;
    const GpsPairReport report = SelectGpsPairs(db, o);
    EXPECT_EQ(report.num_images, 4u);
    EXPECT_EQ(report.num_images_with_gps, 3u);
    EXPECT_EQ(CountImagesWithGps(db), 3u);
    const ImagePairList expected = {{1, 2}, {2, 4}};
    EXPECT_EQ(report.pairs, expected);
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace psfm
