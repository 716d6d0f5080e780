// The pipeline's default GPS geo-referencing (issue 13 item 3b/3c) on the geo-referencing test
// scene: a noisy synthetic model in a random similarity frame, EXIF GPS simulated from the true
// camera centres with noise, camera centres compared with the truth in the result's frame.
#include "parallel/gps_alignment.h"

#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>
#include <unistd.h>

#include "core/check.h"
#include "testing/georef_scene.h"

namespace psfm {
namespace {

testing::GeorefScene MakeScene(int num_images) {
  testing::GeorefSceneOptions options;
  options.num_images = num_images;
  return testing::MakeGeorefScene(GenerateSyntheticBlock(testing::GeorefBlockOptions(options)), options);
}

// 48 images (the BA test), and 150 for the accuracy test: the similarity's error from GPS noise
// falls as sigma / sqrt(N) (48 images at sigma 3 m: mean 1.2 m, max 2.0 m).
const testing::GeorefScene& Scene() {
  static const testing::GeorefScene scene = MakeScene(48);
  return scene;
}
const testing::GeorefScene& LargeScene() {
  static const testing::GeorefScene scene = MakeScene(150);
  return scene;
}

std::vector<ImageRecord> GpsRecords(const std::map<image_t, Eigen::Vector3d>& gps,
                                    const testing::GeorefScene& scene = Scene()) {
  std::vector<ImageRecord> records;
  for (const auto& [id, lla] : gps) {
    ImageRecord r;
    r.image_id = id;
    r.name = scene.model.images.at(id).name;
    r.gps_prior = lla;
    records.push_back(r);
  }
  return records;
}

// Mean and max camera-centre distance to the truth (expressed in the report's frame), metres.
std::pair<double, double> CenterErrorsM(const Reconstruction& model, const GpsAlignmentReport& report,
                                        const testing::GeorefScene& scene = Scene()) {
  double sum = 0, max = 0;
  size_t n = 0;
  for (const auto& [id, image] : scene.block.ground_truth.images) {
    if (!image.registered) continue;
    const Eigen::Vector3d truth =
        report.georef.frame.ToLocal(ProjectionCenter(image.cam_from_world) + scene.crs_origin);
    const double e = (ProjectionCenter(model.images.at(id).cam_from_world) - truth).norm();
    sum += e;
    max = std::max(max, e);
    ++n;
  }
  return {sum / n, max};
}

// Issue 13's test: GPS alignment with 3 m GPS noise puts the camera centres within 1 m of the
// truth on average (similarity only, the default), on 156 images.
TEST(AlignModelToGps, ThreeMetreGpsNoiseGivesCentresWithinOneMetre) {
  const testing::GeorefScene& scene = LargeScene();
  const auto gps = testing::GeorefSimulatedGps(scene, "EPSG:32632", 3.0, 5);
  Reconstruction model = scene.model;
  const GpsAlignmentReport report = AlignModelToGps(GpsRecords(gps, scene), {}, 1, &model);
  ASSERT_TRUE(report.success) << report.message;
  EXPECT_TRUE(report.attempted);
  EXPECT_FALSE(report.priors_in_ba);
  EXPECT_EQ(report.georef.frame.crs, "EPSG:32632");  // UTM zone of the images
  EXPECT_EQ(report.num_images_with_gps, gps.size());
  EXPECT_GE(report.num_inliers, gps.size() - 5);  // |N3(0, 3 m)| > 10 m: 1% of the images
  // Residuals against the GPS are the GPS noise: median horizontal |N2(0, 3)| = 3.5 m.
  EXPECT_GT(report.median_horizontal_m, 2.0);
  EXPECT_LT(report.median_horizontal_m, 5.0);
  const auto [mean, max] = CenterErrorsM(model, report, scene);
  std::printf("GPS sigma 3 m, %zu images: camera centres mean %.3f m, max %.3f m from the truth; %s\n",
              gps.size(), mean, max, report.message.c_str());
  // Measured: mean 0.65 m, max 1.59 m (a block corner: the rotation's lever arm).
  EXPECT_LT(mean, 1.0);
  EXPECT_LT(max, 2.5);
  const nlohmann::json j = report.ToJson();
  EXPECT_TRUE(j["success"].get<bool>());
  EXPECT_EQ(j["crs"], "EPSG:32632");
  EXPECT_EQ(j["georef"]["cameras"].size(), gps.size());
}

// A camera's built-in GPS without a fix (caliterra's Canon SX260: tens of metres): sigma 15 m.
// A fixed 10 m inlier distance keeps only the few images that happen to agree (|N3(0, 15)| <
// 10 m: 7%) and fits the frame to them; the adaptive distance (the default) finds the noise
// and keeps nearly every image, while images 250 m off (a wrong GPS track) stay outliers.
TEST(AlignModelToGps, InlierDistanceAdaptsToNoisyGps) {
  const testing::GeorefScene& scene = LargeScene();
  auto gps = testing::GeorefSimulatedGps(scene, "EPSG:32632", 15.0, 7);
  size_t k = 0, num_wrong = 0;
  for (auto& [id, lla] : gps)
    if (k++ % 10 == 3) {
      lla.x() += 250.0 / 111000.0;  // latitude, degrees: 250 m north
      ++num_wrong;
    }
  Reconstruction adaptive_model = scene.model, fixed_model = scene.model;
  const GpsAlignmentReport adaptive = AlignModelToGps(GpsRecords(gps, scene), {}, 1, &adaptive_model);
  GpsAlignmentOptions fixed_options;
  fixed_options.max_inlier_m = fixed_options.inlier_m;
  const GpsAlignmentReport fixed = AlignModelToGps(GpsRecords(gps, scene), fixed_options, 1, &fixed_model);
  ASSERT_TRUE(adaptive.success) << adaptive.message;
  ASSERT_TRUE(fixed.success) << fixed.message;
  const auto [mean_a, max_a] = CenterErrorsM(adaptive_model, adaptive, scene);
  const auto [mean_f, max_f] = CenterErrorsM(fixed_model, fixed, scene);
  std::printf("GPS sigma 15 m, %zu of %zu images 250 m off: adaptive %s; centres mean %.2f m, max %.2f m\n"
              "  fixed 10 m: %s; centres mean %.2f m, max %.2f m\n",
              num_wrong, gps.size(), adaptive.message.c_str(), mean_a, max_a, fixed.message.c_str(), mean_f, max_f);
  EXPECT_DOUBLE_EQ(fixed.inlier_distance_m, 10.0);
  EXPECT_LT(fixed.num_inliers, gps.size() / 4);
  // Adaptive: every image with a sane GPS is an inlier (a 3D norm beyond 2.19 medians: 1%), the
  // wrong ones are not, and the noise estimate is the simulated sigma.
  EXPECT_GE(adaptive.num_inliers, (gps.size() - num_wrong) * 95 / 100);
  EXPECT_LE(adaptive.num_inliers, gps.size() - num_wrong);
  EXPECT_GT(adaptive.inlier_distance_m, 30.0);
  EXPECT_LT(adaptive.inlier_distance_m, 100.0);
  EXPECT_GT(adaptive.gps_noise_sigma_m, 12.0);
  EXPECT_LT(adaptive.gps_noise_sigma_m, 18.0);
  EXPECT_LT(mean_a, mean_f);
  EXPECT_LT(mean_a, 6.0);
  const nlohmann::json j = adaptive.ToJson();
  EXPECT_DOUBLE_EQ(j["inlier_distance_m"].get<double>(), adaptive.inlier_distance_m);
  EXPECT_DOUBLE_EQ(j["georef"]["gps_noise_sigma_m"].get<double>(), adaptive.gps_noise_sigma_m);
}

// Item 3c: a model bent like a dome (z += c r^2, 5 m at the block's corners), observations
// unchanged. The similarity cannot remove the bend; the final BA with GPS priors pulls the
// cameras onto the GPS and the model back to the truth.
TEST(AlignModelToGps, GpsPriorsInTheBaPullABentModelToTheGps) {
  const auto& scene = Scene();
  const auto gps = testing::GeorefSimulatedGps(scene, "EPSG:32632", 3.0, 6);
  Reconstruction bent = scene.model;
  const Sim3d world_from_model = scene.model_from_world.Inverse();
  Eigen::Vector3d mid = Eigen::Vector3d::Zero();
  double r2max = 0;
  for (const auto& [id, image] : scene.block.ground_truth.images) mid += ProjectionCenter(image.cam_from_world);
  mid /= static_cast<double>(scene.block.ground_truth.images.size());
  for (const auto& [id, image] : scene.block.ground_truth.images)
    r2max = std::max(r2max, (ProjectionCenter(image.cam_from_world) - mid).head<2>().squaredNorm());
  auto bend = [&](const Eigen::Vector3d& model_xyz) {
    Eigen::Vector3d w = world_from_model * model_xyz;
    w.z() += 5.0 * (w - mid).head<2>().squaredNorm() / r2max;
    return scene.model_from_world * w;
  };
  for (auto& [id, image] : bent.images) {
    const Eigen::Vector3d c = bend(ProjectionCenter(image.cam_from_world));
    image.cam_from_world.translation = -(image.cam_from_world.rotation * c);
  }
  for (auto& [id, point] : bent.points3D) point.xyz = bend(point.xyz);

  Reconstruction similarity_only = bent;
  const GpsAlignmentReport plain = AlignModelToGps(GpsRecords(gps), {}, 1, &similarity_only);
  ASSERT_TRUE(plain.success) << plain.message;
  GpsAlignmentOptions with_priors;
  with_priors.prior_sigma_m = 3.0;
  Reconstruction adjusted = bent;
  const GpsAlignmentReport priors = AlignModelToGps(GpsRecords(gps), with_priors, 1, &adjusted);
  ASSERT_TRUE(priors.success) << priors.message;
  EXPECT_TRUE(priors.priors_in_ba);
  EXPECT_TRUE(priors.georef.ba.success);
  const auto [plain_mean, plain_max] = CenterErrorsM(similarity_only, plain);
  const auto [prior_mean, prior_max] = CenterErrorsM(adjusted, priors);
  std::printf("bent model: similarity only mean %.3f m max %.3f m (median |C - GPS| %.2f / %.2f m); with GPS priors "
              "mean %.3f m max %.3f m (%.2f / %.2f m)\n",
              plain_mean, plain_max, plain.median_horizontal_m, plain.median_vertical_m, prior_mean, prior_max,
              priors.median_horizontal_m, priors.median_vertical_m);
  // Measured: similarity only mean 1.77 m, max 4.77 m; with priors mean 1.38 m, max 2.05 m (the
  // GPS-noise floor of 48 images: 1.2 m mean, 2.0 m max without a bend).
  EXPECT_GT(plain_max, 3.0);
  EXPECT_LT(prior_max, 0.6 * plain_max);
  EXPECT_LT(prior_mean, 0.9 * plain_mean);
  EXPECT_LT(priors.median_vertical_m, plain.median_vertical_m);
}

TEST(AlignModelToGps, RefusesTooFewCollinearOrDisabled) {
  const auto& scene = Scene();
  auto gps = testing::GeorefSimulatedGps(scene, "EPSG:32632", 1.0, 7);
  Reconstruction model = scene.model;
  GpsAlignmentOptions off;
  off.enabled = false;
  EXPECT_FALSE(AlignModelToGps(GpsRecords(gps), off, 1, &model).attempted);
  EXPECT_FALSE(AlignModelToGps({}, {}, 1, &model).attempted);
  // Three images of one strip only (nearly collinear): refused, model unchanged.
  std::map<image_t, Eigen::Vector3d> strip;
  for (const auto& [id, lla] : gps) {
    if (strip.size() < 3) strip[id] = lla;
  }
  std::map<image_t, Eigen::Vector3d> two(strip.begin(), std::next(strip.begin(), 2));
  GpsAlignmentReport r = AlignModelToGps(GpsRecords(two), {}, 1, &model);
  EXPECT_TRUE(r.attempted);
  EXPECT_FALSE(r.success);
  EXPECT_NE(r.message.find("at least 3"), std::string::npos);
  r = AlignModelToGps(GpsRecords(strip), {}, 1, &model);
  EXPECT_FALSE(r.success);
  EXPECT_NE(r.message.find("collinear"), std::string::npos) << r.message;
  const auto& first = *model.images.begin();
  EXPECT_EQ(first.second.cam_from_world.translation, scene.model.images.at(first.first).cam_from_world.translation);
  GpsAlignmentOptions bad;
  bad.prior_sigma_m = -1;
  EXPECT_THROW(bad.Check(), InputError);
  GpsAlignmentOptions cap_below;
  cap_below.max_inlier_m = cap_below.inlier_m / 2;
  EXPECT_THROW(cap_below.Check(), InputError);
}

TEST(WriteGpsAlignmentOutputs, OffsetFileRoundTripsAndStaleFilesGo) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("psfm_gps_alignment_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const auto gps = testing::GeorefSimulatedGps(Scene(), "EPSG:32632", 1.0, 8);
  Reconstruction model = Scene().model;
  const GpsAlignmentReport report = AlignModelToGps(GpsRecords(gps), {}, 1, &model);
  ASSERT_TRUE(report.success);
  WriteGpsAlignmentOutputs(report, dir.string());
  const LocalFrame frame = ReadOffsetFile((dir / "offset.txt").string());
  EXPECT_EQ(frame.crs, "EPSG:32632");
  EXPECT_LT((frame.offset - report.georef.frame.offset).norm(), 1e-6);
  EXPECT_TRUE(fs::exists(dir / "gps_residuals.csv"));
  WriteGpsAlignmentOutputs(GpsAlignmentReport(), dir.string());  // a later run without GPS
  EXPECT_FALSE(fs::exists(dir / "offset.txt"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace psfm
