// WriteSurvey (survey_writer.cc): the files of a rendered survey.
#include "synth/survey.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/check.h"
#include "features/exif.h"
#include "features/image_reader.h"
#include "georef/coordinates.h"
#include "georef/gcp.h"
#include "scene/colmap_io.h"
#include "testing/render_fixtures.h"

namespace psfm {
namespace {

namespace fs = std::filesystem;

using testing::TinySurvey;

std::string ReadBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

TEST(WriteSurvey, WritesAllFilesAndExactGcpObservations) {
  const std::string dir = testing::MakeTempDir("psfm-survey") + "/survey";
  const SurveyOptions options = TinySurvey("png");
  const SurveyReport report = WriteSurvey(options, dir, false);
  ASSERT_TRUE(report.success);
  EXPECT_GE(report.num_images, 6);
  for (const char* f : {"cameras.txt", "gcp_list.txt", "control.txt", "ground_truth/cameras.txt",
                        "ground_truth/images.txt", "ground_truth/points3D.txt", "ground_truth/gps.txt",
                        "ground_truth/offset.txt"})
    EXPECT_TRUE(fs::exists(fs::path(dir) / f)) << f;
  // No temporary directory left behind.
  for (const auto& e : fs::directory_iterator(fs::path(dir).parent_path()))
    EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos);

  const Reconstruction gt = ReadColmapModel(dir + "/ground_truth");
  ASSERT_EQ(static_cast<int>(gt.images.size()), report.num_images);
  for (const auto& [id, im] : gt.images) {
    const cv::Mat img = cv::imread(dir + "/images/" + im.name, cv::IMREAD_COLOR);
    ASSERT_FALSE(img.empty()) << im.name;
    EXPECT_EQ(img.cols, 320);
    EXPECT_EQ(img.rows, 240);
  }
  const std::vector<Camera> cameras = ReadCamerasText(dir + "/cameras.txt");
  ASSERT_EQ(cameras.size(), 1u);
  EXPECT_EQ(cameras[0].params, gt.cameras.at(1).params);
  EXPECT_TRUE(cameras[0].HasDistortion());

  // gcp_list.txt parses; every observation is the exact projection of the GCP (geo - offset).
  const GcpList gcps = ReadGcpList(dir + "/gcp_list.txt");
  EXPECT_EQ(gcps.crs, "EPSG:32632");
  EXPECT_EQ(static_cast<int>(gcps.points.size()), report.num_gcps);
  EXPECT_GE(report.num_gcps, 3);
  std::map<std::string, const Image*> by_name;
  for (const auto& [id, im] : gt.images) by_name[im.name] = &im;
  int num_obs = 0;
  for (const auto& p : gcps.points) {
    EXPECT_GT(p.xyz.x(), 400000);
    EXPECT_GT(p.xyz.y(), 5000000);
    const Eigen::Vector3d local = p.xyz - options.geo_offset;
    for (const auto& o : p.observations) {
      ASSERT_TRUE(by_name.count(o.image_name)) << o.image_name;
      Eigen::Vector2d px;
      ASSERT_TRUE(ProjectToImage(gt.cameras.at(1), by_name[o.image_name]->cam_from_world * local, &px));
      EXPECT_LT((px - o.xy).norm(), 1e-6) << p.name << " in " << o.image_name;
      ++num_obs;
    }
  }
  EXPECT_EQ(num_obs, report.num_gcp_observations);
  EXPECT_GT(num_obs, 2 * report.num_gcps);

  const std::vector<std::string> control = ReadControlList(dir + "/control.txt");
  EXPECT_EQ(control.size(), 3u);
  for (const auto& name : control) EXPECT_GE(gcps.Find(name), 0) << name;
  // GT points are the GCPs.
  EXPECT_EQ(gt.points3D.size(), gcps.points.size());
}

TEST(WriteSurvey, GcpTargetsAreVisibleCheckers) {
  const std::string dir = testing::MakeTempDir("psfm-survey") + "/s";
  SurveyOptions options = TinySurvey("png");
  options.render.noise_sigma_dn = 0;
  WriteSurvey(options, dir, false);
  const GcpList gcps = ReadGcpList(dir + "/gcp_list.txt");
  const double half_quadrant_px = 0.25 * options.gcp_size_m / (60.0 / 260.0);  // ~1.6 px
  int checked = 0;
  for (const auto& p : gcps.points) {
    for (const auto& o : p.observations) {
      const cv::Mat g = cv::imread(dir + "/images/" + o.image_name, cv::IMREAD_GRAYSCALE);
      auto at = [&](double dx, double dy) {
        return static_cast<double>(g.at<uint8_t>(static_cast<int>(std::lround(o.xy.y() + dy)),
                                                 static_cast<int>(std::lround(o.xy.x() + dx))));
      };
      const double d = std::max(1.5, half_quadrant_px);
      const double diag1 = 0.5 * (at(d, d) + at(-d, -d)), diag2 = 0.5 * (at(d, -d) + at(-d, d));
      EXPECT_GT(std::abs(diag1 - diag2), 60) << p.name << " in " << o.image_name;
      ++checked;
    }
  }
  EXPECT_GT(checked, 5);
}

TEST(WriteSurvey, SameSeedGivesIdenticalBytes) {
  const std::string base = testing::MakeTempDir("psfm-survey");
  const SurveyOptions options = TinySurvey("png");
  WriteSurvey(options, base + "/a", false);
  WriteSurvey(options, base + "/b", false);
  int files = 0;
  for (const auto& e : fs::recursive_directory_iterator(base + "/a")) {
    if (!e.is_regular_file()) continue;
    const fs::path rel = fs::relative(e.path(), base + "/a");
    EXPECT_EQ(ReadBytes(e.path()), ReadBytes(fs::path(base + "/b") / rel)) << rel;
    ++files;
  }
  EXPECT_GT(files, 10);
}

TEST(WriteSurvey, JpegsCarryExifGps) {
  const std::string dir = testing::MakeTempDir("psfm-survey") + "/j";
  const SurveyOptions options = TinySurvey("jpg");
  const SurveyReport report = WriteSurvey(options, dir, false);
  std::ifstream gps(dir + "/ground_truth/gps.txt");
  std::string line;
  int n = 0;
  CrsTransformer crs("EPSG:32632");
  const Reconstruction gt = ReadColmapModel(dir + "/ground_truth");
  std::map<std::string, Eigen::Vector3d> centers;
  for (const auto& [id, im] : gt.images) centers[im.name] = ProjectionCenter(im.cam_from_world);
  while (std::getline(gps, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream s(line);
    std::string name;
    Eigen::Vector3d lla;
    s >> name >> lla[0] >> lla[1] >> lla[2];
    const ImageExif exif = ReadImageExif(dir + "/images/" + name);
    ASSERT_TRUE(exif.gps.has_value()) << name;
    EXPECT_NEAR((*exif.gps)[0], lla[0], 1e-7);
    EXPECT_NEAR((*exif.gps)[1], lla[1], 1e-7);
    EXPECT_NEAR((*exif.gps)[2], lla[2], 1e-2);
    ASSERT_TRUE(exif.focal_length_mm.has_value());
    EXPECT_NEAR(*FocalLengthPxFromExif(exif, 320, 240), 260.0, 0.5);
    // GPS = exact centre + metre-level noise.
    const Eigen::Vector3d local = crs.FromWgs84(lla) - options.geo_offset;
    EXPECT_LT((local - centers.at(name)).head<2>().norm(), 5 * options.gps_sigma_horizontal_m);
    EXPECT_GT((local - centers.at(name)).norm(), 1e-3);
    ++n;
  }
  EXPECT_EQ(n, report.num_images);
}

TEST(WriteSurvey, RefusesNonEmptyOutputUnlessOverwrite) {
  const std::string dir = testing::MakeTempDir("psfm-survey");
  std::ofstream(dir + "/keep.txt") << "x";
  const SurveyOptions options = TinySurvey("png");
  EXPECT_THROW(WriteSurvey(options, dir, false), InputError);
  EXPECT_TRUE(fs::exists(dir + "/keep.txt"));
  EXPECT_TRUE(WriteSurvey(options, dir, true).success);
  EXPECT_FALSE(fs::exists(dir + "/keep.txt"));
  EXPECT_TRUE(fs::exists(dir + "/gcp_list.txt"));
}

}  // namespace
}  // namespace psfm
