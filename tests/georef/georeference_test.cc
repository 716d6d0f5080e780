#include "georef/georeference.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/check.h"
#include "testing/georef_scene.h"

namespace psfm {
namespace {

const testing::GeorefScene& Scene() {
  static const testing::GeorefScene scene = [] {
    const testing::GeorefSceneOptions options;
    return testing::MakeGeorefScene(GenerateSyntheticBlock(testing::GeorefBlockOptions(options)), options);
  }();
  return scene;
}

// The main run (3 spread control points, default options), shared by several tests.
const GeoreferenceResult& MainResult() {
  static const GeoreferenceResult result =
      GeoreferenceWithGcps(Scene().model, Scene().gcps, testing::GeorefSpreadControlNames(), {});
  return result;
}

std::string InputErrorOf(const std::function<void()>& fn) {
  try {
    fn();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// Camera centres of the result against the ground truth expressed in the result's frame.
double MeanCenterErrorM(const GeoreferenceResult& result) {
  const auto& scene = Scene();
  double sum = 0;
  size_t n = 0;
  for (const auto& [id, image] : scene.block.ground_truth.images) {
    if (!image.registered) continue;
    const Eigen::Vector3d gt_local = result.report.frame.ToLocal(ProjectionCenter(image.cam_from_world) + scene.crs_origin);
    sum += (ProjectionCenter(result.model.images.at(id).cam_from_world) - gt_local).norm();
    ++n;
  }
  return sum / n;
}

TEST(GeoreferenceWithGcps, ThreeControlPointsMeetTable3Accuracy) {
  const auto& scene = Scene();
  const double gsd = scene.block.gsd_m;
  const GeoreferenceResult& result = MainResult();
  const GeoreferenceReport& report = result.report;
  ASSERT_TRUE(report.success) << report.message;
  EXPECT_EQ(report.mode, "gcp");
  EXPECT_EQ(report.frame.crs, "EPSG:32632");
  EXPECT_EQ(report.control_points.size(), 3u);
  EXPECT_EQ(report.check_points.size(), 6u);
  EXPECT_EQ(report.check_stats.count, 6u);
  EXPECT_TRUE(report.ba_run && report.ba.success);
  EXPECT_LT(report.ba.final_rmse_px, 0.8);
  EXPECT_NEAR(report.gsd_m, gsd, 0.2 * gsd);  // estimated from the model
  const Eigen::Vector3d mean_gsd = report.check_stats.mean_abs_m / gsd;
  // Measured 0.18 / 0.18 / 0.74 GSD (the paper's goal: 1.5 / 1.5 / 2.5); asserted within 3x.
  EXPECT_LE(mean_gsd.x(), 0.54);
  EXPECT_LE(mean_gsd.y(), 0.54);
  EXPECT_LE(mean_gsd.z(), 2.2);
  EXPECT_LT(MeanCenterErrorM(result), 3 * gsd);
  RecordProperty("check_mean_abs_gsd_x", std::to_string(mean_gsd.x()));
  RecordProperty("check_mean_abs_gsd_y", std::to_string(mean_gsd.y()));
  RecordProperty("check_mean_abs_gsd_z", std::to_string(mean_gsd.z()));
  std::printf("check points: mean |X| %.2f |Y| %.2f |Z| %.2f GSD, max |X| %.2f |Y| %.2f |Z| %.2f GSD (GSD %.4f m)\n",
              mean_gsd.x(), mean_gsd.y(), mean_gsd.z(), report.check_stats.max_abs_m.x() / gsd,
              report.check_stats.max_abs_m.y() / gsd, report.check_stats.max_abs_m.z() / gsd, gsd);
}

// One of five control points surveyed 50 m off: flagged by name (warning, report, CSV), left
// out, and the adjustment on the other four meets the accuracy of the clean run. Kept in the
// adjustment it distorts the model (the BA RMSE rise is warned about).
TEST(GeoreferenceWithGcps, ControlPointFiftyMetresOffIsFlaggedAndLeftOut) {
  const auto& scene = Scene();
  const double gsd = scene.block.gsd_m;
  GcpList gcps = scene.gcps;
  gcps.points[gcps.Find("gcp_9")].xyz += Eigen::Vector3d(30, 40, 0);
  const std::vector<std::string> control = {"gcp_1", "gcp_3", "gcp_5", "gcp_7", "gcp_9"};
  GeoreferenceOptions keep;
  keep.refit_without_flagged = false;
  const GeoreferenceResult kept = GeoreferenceWithGcps(scene.model, gcps, control, keep);
  ASSERT_TRUE(kept.report.success) << kept.report.message;
  std::printf("bad control point kept: BA RMSE %.2f px, check mean |X| %.2f |Y| %.2f |Z| %.2f GSD\n",
              kept.report.ba.final_rmse_px, kept.report.check_stats.mean_abs_m.x() / gsd,
              kept.report.check_stats.mean_abs_m.y() / gsd, kept.report.check_stats.mean_abs_m.z() / gsd);
  for (const auto& r : kept.report.control_points)
    std::printf("  %s residual %.3f m\n", r.name.c_str(), r.residual_m.norm());
  EXPECT_EQ(kept.report.flagged_control_points, std::vector<std::string>{"gcp_9"});
  EXPECT_FALSE(kept.report.refit_without_flagged);
  bool rmse_warned = false;
  for (const auto& w : kept.report.warnings) rmse_warned |= w.find("raised the reprojection RMSE") != std::string::npos;
  EXPECT_TRUE(rmse_warned);

  const GeoreferenceResult result = GeoreferenceWithGcps(scene.model, gcps, control, {});
  const GeoreferenceReport& report = result.report;
  ASSERT_TRUE(report.success) << report.message;
  EXPECT_EQ(report.flagged_control_points, std::vector<std::string>{"gcp_9"});
  EXPECT_TRUE(report.refit_without_flagged);
  bool warned = false;
  for (const auto& w : report.warnings) warned |= w.find("control point 'gcp_9' is off by") != std::string::npos;
  EXPECT_TRUE(warned);
  ASSERT_EQ(report.control_points.size(), 5u);
  for (const auto& r : report.control_points) {
    EXPECT_EQ(r.flagged, r.name == "gcp_9") << r.name;
    if (r.flagged) {
      EXPECT_NEAR(r.residual_m.norm(), 50.0, 1.0);  // the model is not pulled by it
    }
  }
  EXPECT_EQ(report.control_stats.count, 4u);
  EXPECT_EQ(report.check_stats.count, 4u);
  EXPECT_LT(report.ba.final_rmse_px, 0.8);
  const Eigen::Vector3d mean_gsd = report.check_stats.mean_abs_m / gsd;
  EXPECT_LE(mean_gsd.x(), 1.5);
  EXPECT_LE(mean_gsd.y(), 1.5);
  EXPECT_LE(mean_gsd.z(), 2.5);
  std::printf("re-run without it: BA RMSE %.2f px, check mean |X| %.2f |Y| %.2f |Z| %.2f GSD\n",
              report.ba.final_rmse_px, mean_gsd.x(), mean_gsd.y(), mean_gsd.z());
  // The clean run flags nothing.
  EXPECT_TRUE(MainResult().report.flagged_control_points.empty());

  // Written out: residuals.csv type, accuracy.csv set and column, report.json flag.
  const std::filesystem::path dir = testing::GeorefTempDir("georef_flagged");
  WriteGeoreferenceOutputs(dir.string(), result, ColmapFormat::kText);
  std::ifstream residuals(dir / "residuals.csv");
  std::stringstream all;
  all << residuals.rdbuf();
  EXPECT_NE(all.str().find("gcp_9,control_flagged,"), std::string::npos) << all.str();
  std::ifstream accuracy(dir / "accuracy.csv");
  std::string line, flagged_row;
  std::getline(accuracy, line);
  EXPECT_NE(line.find(",flagged"), std::string::npos) << line;
  while (std::getline(accuracy, line))
    if (line.rfind("flagged_control_points,m,1,", 0) == 0) flagged_row = line;
  EXPECT_NE(flagged_row.find(",gcp_9"), std::string::npos) << flagged_row;
  std::ifstream json_in(dir / "report.json");
  const nlohmann::json j = nlohmann::json::parse(json_in);
  EXPECT_EQ(j["georef"]["flagged_control_points"], nlohmann::json::array({"gcp_9"}));
  bool json_flag = false;
  for (const auto& cp : j["georef"]["control_points"])
    if (cp["name"] == "gcp_9") json_flag = cp["flagged"].get<bool>();
  EXPECT_TRUE(json_flag);
  std::filesystem::remove_all(dir);
}

// Without the BA the result is the input moved by the reported similarity, nothing else: every
// camera centre and point maps through local_from_model, tracks and registrations are kept.
// The two observations of `gcp` (indices) whose ground-truth rays to the point x meet at the
// smallest (or largest) angle, and that angle in degrees.
std::pair<size_t, size_t> ObservationPairByAngle(const GroundControlPoint& gcp, const Eigen::Vector3d& x,
                                                 bool smallest, double* angle_deg) {
  std::vector<std::pair<size_t, Eigen::Vector3d>> centers;
  for (size_t k = 0; k < gcp.observations.size(); ++k)
    for (const auto& [id, image] : Scene().block.ground_truth.images)
      if (image.name == gcp.observations[k].image_name) centers.emplace_back(k, ProjectionCenter(image.cam_from_world));
  std::pair<size_t, size_t> pick;
  *angle_deg = smallest ? 180 : 0;
  for (size_t a = 0; a < centers.size(); ++a)
    for (size_t b = a + 1; b < centers.size(); ++b) {
      const double angle = TriangulationAngleDeg(centers[a].second, centers[b].second, x);
      if (smallest ? angle < *angle_deg : angle > *angle_deg) *angle_deg = angle, pick = {centers[a].first, centers[b].first};
    }
  return pick;
}

const PointResidual* FindResidual(const GeoreferenceReport& report, const std::string& name) {
  for (const auto* list : {&report.control_points, &report.check_points})
    for (const auto& r : *list)
      if (r.name == name) return &r;
  return nullptr;
}

// The clean scene: nothing dropped or flagged, and every GCP's triangulation reported.
TEST(GeoreferenceWithGcps, CleanScenePassesTheTriangulationChecks) {
  const GeoreferenceReport& report = MainResult().report;
  EXPECT_TRUE(report.dropped_observations.empty());
  EXPECT_TRUE(report.flagged_check_points.empty());
  for (const auto& r : report.check_points) {
    EXPECT_FALSE(r.flagged) << r.name << ": " << r.flag_reason;
    EXPECT_GT(r.max_ray_angle_deg, 10) << r.name;
    EXPECT_LT(r.max_reprojection_px, 4) << r.name;
    EXPECT_GT(r.sigma_per_px_gsd, 0.1) << r.name;
    EXPECT_LT(r.sigma_per_px_gsd, 5) << r.name;
  }
}

// A check point with one observation 40 px off among several: that observation is dropped
// (warned, listed) and the point is as accurate as in the clean run.
TEST(GeoreferenceWithGcps, DisagreeingObservationIsDroppedAndReported) {
  const auto& scene = Scene();
  const double gsd = scene.block.gsd_m;
  GcpList gcps = scene.gcps;
  GroundControlPoint& gcp = gcps.points[gcps.Find("gcp_5")];
  ASSERT_GE(gcp.observations.size(), 4u);
  gcp.observations[1].xy += Eigen::Vector2d(30, -26.5);
  const GeoreferenceResult result = GeoreferenceWithGcps(scene.model, gcps, testing::GeorefSpreadControlNames(), {});
  const GeoreferenceReport& report = result.report;
  ASSERT_TRUE(report.success) << report.message;
  EXPECT_EQ(report.dropped_observations, std::vector<std::string>{"gcp_5: " + gcp.observations[1].image_name});
  bool warned = false;
  for (const auto& w : report.warnings) warned |= w.find("GCP 'gcp_5': its observation in") != std::string::npos;
  EXPECT_TRUE(warned);
  const PointResidual* r = FindResidual(report, "gcp_5");
  ASSERT_NE(r, nullptr);
  EXPECT_FALSE(r->flagged) << r->flag_reason;
  EXPECT_EQ(r->num_observations, gcp.observations.size() - 1);
  EXPECT_LT(r->residual_m.norm(), 3 * gsd);
  EXPECT_LT(r->max_reprojection_px, 4);
  EXPECT_EQ(report.check_stats.count, 6u);
}

// A check point seen in only the two images whose rays meet at the smallest angle: flagged as a
// weak ray geometry, listed with the reason (CSV and JSON) and left out of the statistics.
TEST(GeoreferenceWithGcps, NearlyParallelRaysAreFlagged) {
  const auto& scene = Scene();
  GcpList gcps = scene.gcps;
  GroundControlPoint& gcp = gcps.points[gcps.Find("gcp_5")];
  const Eigen::Vector3d x = scene.gcp_world[static_cast<size_t>(gcps.Find("gcp_5"))];
  ASSERT_GE(gcp.observations.size(), 3u);
  double smallest = 0;
  const std::pair<size_t, size_t> pick = ObservationPairByAngle(gcp, x, /*smallest=*/true, &smallest);
  // Two rays at angle a: about sqrt(2) / sin(a) GSD per pixel in depth (GSD = depth / focal),
  // so above the default 5 GSD below 16 degrees.
  ASSERT_LT(smallest, 14.0);
  gcp.observations = {gcp.observations[pick.first], gcp.observations[pick.second]};
  const GeoreferenceResult result = GeoreferenceWithGcps(scene.model, gcps, testing::GeorefSpreadControlNames(), {});
  const GeoreferenceReport& report = result.report;
  ASSERT_TRUE(report.success) << report.message;
  EXPECT_EQ(report.flagged_check_points, std::vector<std::string>{"gcp_5"});
  const PointResidual* r = FindResidual(report, "gcp_5");
  ASSERT_NE(r, nullptr);
  EXPECT_TRUE(r->flagged);
  EXPECT_NE(r->flag_reason.find("weak ray geometry"), std::string::npos) << r->flag_reason;
  EXPECT_NEAR(r->max_ray_angle_deg, smallest, 0.5);
  std::printf("gcp_5 in 2 images: ray angle %.2f deg, %.2f GSD per pixel\n", r->max_ray_angle_deg, r->sigma_per_px_gsd);
  // Measured 7.51 at 10.10 degrees (sqrt(2) / sin: 8.06).
  const double expected = std::sqrt(2.0) / std::sin(smallest * M_PI / 180);
  EXPECT_NEAR(r->sigma_per_px_gsd, expected, 0.2 * expected);
  EXPECT_EQ(report.check_stats.count, 5u);
  EXPECT_NE(report.message.find("1 check point(s) flagged"), std::string::npos) << report.message;

  const std::filesystem::path dir = testing::GeorefTempDir("georef_weak");
  WriteGeoreferenceOutputs(dir.string(), result, ColmapFormat::kText);
  std::ifstream residuals(dir / "residuals.csv");
  std::stringstream all;
  all << residuals.rdbuf();
  EXPECT_NE(all.str().find("gcp_5,check_flagged,1,2,"), std::string::npos) << all.str();
  EXPECT_NE(all.str().find("\"weak ray geometry:"), std::string::npos) << all.str();
  std::ifstream json_in(dir / "report.json");
  const nlohmann::json j = nlohmann::json::parse(json_in);
  EXPECT_EQ(j["georef"]["flagged_check_points"], nlohmann::json::array({"gcp_5"}));
  std::filesystem::remove_all(dir);
}

// A check point seen in two images whose marks are not the same ground point: its rays miss
// each other, it is flagged as disagreeing (two observations: nothing can be dropped).
TEST(GeoreferenceWithGcps, TwoDisagreeingObservationsAreFlagged) {
  const auto& scene = Scene();
  GcpList gcps = scene.gcps;
  GroundControlPoint& gcp = gcps.points[gcps.Find("gcp_5")];
  const Eigen::Vector3d x = scene.gcp_world[static_cast<size_t>(gcps.Find("gcp_5"))];
  double largest = 0;
  const std::pair<size_t, size_t> pick = ObservationPairByAngle(gcp, x, /*smallest=*/false, &largest);
  gcp.observations = {gcp.observations[pick.first], gcp.observations[pick.second]};
  gcp.observations[1].xy += Eigen::Vector2d(25, 25);
  const GeoreferenceResult result = GeoreferenceWithGcps(scene.model, gcps, testing::GeorefSpreadControlNames(), {});
  ASSERT_TRUE(result.report.success) << result.report.message;
  const PointResidual* r = FindResidual(result.report, "gcp_5");
  ASSERT_NE(r, nullptr);
  EXPECT_TRUE(r->flagged);
  EXPECT_NE(r->flag_reason.find("observations disagree"), std::string::npos) << r->flag_reason;
  EXPECT_GT(r->max_reprojection_px, 4);
  EXPECT_TRUE(result.report.dropped_observations.empty());
}

TEST(GeoreferenceWithGcps, SimilarityOnlyResultIsTheInputTransformed) {
  const auto& scene = Scene();
  GeoreferenceOptions options;
  options.run_ba = false;
  const GeoreferenceResult result =
      GeoreferenceWithGcps(scene.model, scene.gcps, testing::GeorefSpreadControlNames(), options);
  ASSERT_TRUE(result.report.success) << result.report.message;
  const Sim3d& sim = result.report.local_from_model;
  EXPECT_GT(std::abs(sim.scale - 1.0) + sim.translation.norm(), 1e-3);  // not the identity
  ASSERT_EQ(result.model.images.size(), scene.model.images.size());
  size_t num_registered = 0;
  for (const auto& [id, image] : scene.model.images) {
    const Image& moved = result.model.images.at(id);
    ASSERT_EQ(moved.registered, image.registered) << id;
    if (!image.registered) continue;
    ++num_registered;
    const Eigen::Vector3d expected = sim * ProjectionCenter(image.cam_from_world);
    EXPECT_LT((ProjectionCenter(moved.cam_from_world) - expected).norm(), 1e-6 * sim.scale) << id;
  }
  EXPECT_GT(num_registered, 10u);
  ASSERT_EQ(result.model.points3D.size(), scene.model.points3D.size());
  for (const auto& [id, point] : scene.model.points3D) {
    const Point3D& moved = result.model.points3D.at(id);
    EXPECT_LT((moved.xyz - sim * point.xyz).norm(), 1e-6 * sim.scale) << id;
    EXPECT_EQ(moved.track.size(), point.track.size()) << id;
  }
}

TEST(GeoreferenceWithGcps, SimilarityOnlyIsLessAccurateThanAbsoluteBa) {
  const auto& scene = Scene();
  GeoreferenceOptions options;
  options.run_ba = false;
  const GeoreferenceResult sim_only = GeoreferenceWithGcps(scene.model, scene.gcps, testing::GeorefSpreadControlNames(), options);
  ASSERT_TRUE(sim_only.report.success);
  EXPECT_FALSE(sim_only.report.ba_run);
  // Still a sensible alignment: check points within a few GSD of the survey.
  EXPECT_LT(sim_only.report.check_stats.rmse_3d_m, 10 * scene.block.gsd_m);
  EXPECT_GT(sim_only.report.check_stats.rmse_3d_m, MainResult().report.check_stats.rmse_3d_m);
}

TEST(GeoreferenceWithGcps, AllControlNoChecks) {
  const auto& scene = Scene();
  std::vector<std::string> all;
  for (const auto& p : scene.gcps.points) all.push_back(p.name);
  const GeoreferenceResult result = GeoreferenceWithGcps(scene.model, scene.gcps, all, {});
  ASSERT_TRUE(result.report.success);
  EXPECT_TRUE(result.report.check_points.empty());
  EXPECT_EQ(result.report.control_stats.count, all.size());
  EXPECT_LT(result.report.control_stats.mean_abs_m.maxCoeff(), 1.0 * scene.block.gsd_m);
}

TEST(GeoreferenceWithGcps, GeographicGcpFileIsConvertedToUtm) {
  const auto& scene = Scene();
  GcpList lonlat = scene.gcps;
  lonlat.crs = "EPSG:4326";
  CrsTransformer utm("EPSG:32632");
  for (auto& p : lonlat.points) {
    const Eigen::Vector3d lla = utm.ToWgs84(p.xyz);
    p.xyz = Eigen::Vector3d(lla.y(), lla.x(), lla.z());
  }
  const GeoreferenceResult result = GeoreferenceWithGcps(scene.model, lonlat, testing::GeorefSpreadControlNames(), {});
  ASSERT_TRUE(result.report.success);
  EXPECT_EQ(result.report.frame.crs, "EPSG:32632");
  EXPECT_LE(result.report.check_stats.mean_abs_m.head<2>().maxCoeff(), 1.5 * scene.block.gsd_m);
}

TEST(GeoreferenceWithGcps, CoordinatesOfResizedImagesAreScaled) {
  const auto& scene = Scene();
  const Camera& camera = scene.model.cameras.begin()->second;
  const double long_side = std::max(camera.width, camera.height);
  // The file as if its pixels were picked on copies resized to 40% (long side 0.4 * W).
  GcpList resized = scene.gcps;
  for (auto& p : resized.points)
    for (auto& obs : p.observations) obs.xy *= 0.4;
  GeoreferenceOptions options;
  options.gcp_image_long_side_px = 0.4 * long_side;
  const GeoreferenceResult scaled = GeoreferenceWithGcps(scene.model, resized, testing::GeorefSpreadControlNames(), options);
  ASSERT_TRUE(scaled.report.success) << scaled.report.message;
  EXPECT_TRUE(scaled.report.warnings.empty());
  const ResidualStatistics& main = MainResult().report.check_stats;
  EXPECT_EQ(scaled.report.check_stats.count, main.count);
  EXPECT_NEAR(scaled.report.check_stats.rmse_3d_m, main.rmse_3d_m, 1e-9 + 1e-3 * main.rmse_3d_m);

  // Pixels beyond the image are reported (the usual sign of coordinates on another scale).
  GcpList enlarged = scene.gcps;
  for (auto& obs : enlarged.points[0].observations) obs.xy *= 3.0;
  const GeoreferenceResult outside = GeoreferenceWithGcps(scene.model, enlarged, {"gcp_3", "gcp_7", "gcp_9"}, {});
  bool warned = false;
  for (const std::string& w : outside.report.warnings)
    warned = warned || (w.find("'gcp_1'") != std::string::npos && w.find("outside") != std::string::npos);
  EXPECT_TRUE(warned);
  options.gcp_image_long_side_px = -1;
  EXPECT_THROW(options.Check(), InputError);
}

TEST(GeoreferenceWithGcps, BadInputNamesThePoint) {
  const auto& scene = Scene();
  const Reconstruction& model = scene.model;
  auto run = [&](const GcpList& gcps, const std::vector<std::string>& control) {
    return InputErrorOf([&] { GeoreferenceWithGcps(model, gcps, control, {}); });
  };
  const std::vector<std::string> control = testing::GeorefSpreadControlNames();
  EXPECT_NE(run(scene.gcps, {"gcp_1", "gcp_3", "nope"}).find("'nope'"), std::string::npos);
  EXPECT_NE(run(scene.gcps, {"gcp_1", "gcp_3"}).find("at least 3"), std::string::npos);

  // An observation on an image outside the model is ignored with a warning naming it.
  GcpList other_image = scene.gcps;
  other_image.points[4].observations.push_back(other_image.points[4].observations[0]);
  other_image.points[4].observations.back().image_name = "missing.jpg";
  const GeoreferenceResult ignored = GeoreferenceWithGcps(model, other_image, control, {});
  ASSERT_TRUE(ignored.report.success) << ignored.report.message;
  ASSERT_EQ(ignored.report.warnings.size(), 1u);
  EXPECT_NE(ignored.report.warnings[0].find("'missing.jpg'"), std::string::npos);
  EXPECT_NE(ignored.report.warnings[0].find("'gcp_5'"), std::string::npos);
  EXPECT_EQ(ignored.report.check_stats.count, scene.gcps.points.size() - control.size());

  // A control point (gcp_8) needs two registered views.
  GcpList one_view = scene.gcps;
  one_view.points[7].observations.resize(1);
  const std::string view_error = run(one_view, control);
  EXPECT_NE(view_error.find("control point 'gcp_8'"), std::string::npos) << view_error;
  EXPECT_NE(view_error.find("at least 2"), std::string::npos);

  // A check point (gcp_6) with one view is left out with a warning; the others are still checked.
  GcpList one_check_view = scene.gcps;
  one_check_view.points[5].observations.resize(1);
  const GeoreferenceResult lenient = GeoreferenceWithGcps(model, one_check_view, control, {});
  ASSERT_TRUE(lenient.report.success) << lenient.report.message;
  ASSERT_EQ(lenient.report.warnings.size(), 1u);
  EXPECT_NE(lenient.report.warnings[0].find("check point 'gcp_6'"), std::string::npos) << lenient.report.warnings[0];
  EXPECT_EQ(lenient.report.check_points.size(), scene.gcps.points.size() - control.size());
  EXPECT_EQ(lenient.report.check_stats.count, lenient.report.check_points.size() - 1);

  // An unregistered image does not count.
  Reconstruction partial = model;
  GcpList two_views = scene.gcps;
  two_views.points[0].observations.resize(2);  // gcp_1, a control point
  for (auto& [id, image] : partial.images) {
    if (image.name == two_views.points[0].observations[1].image_name) image.registered = false;
  }
  EXPECT_NE(InputErrorOf([&] { GeoreferenceWithGcps(partial, two_views, control, {}); }).find("'gcp_1'"),
            std::string::npos);

  GcpList bad_crs = scene.gcps;
  bad_crs.crs = "EPSG:999999";
  EXPECT_NE(run(bad_crs, control).find("EPSG:999999"), std::string::npos);
}

TEST(GeoreferenceWithGps, AlignmentWithinGpsNoise) {
  const auto& scene = Scene();
  const double sigma_m = 1.0;
  const auto gps = testing::GeorefSimulatedGps(scene, "EPSG:32632", sigma_m, 3);
  GeoreferenceOptions options;
  options.gps_sigma_m = sigma_m;
  options.gps_crs = "EPSG:32632";
  const GeoreferenceResult result = GeoreferenceWithGps(scene.model, gps, options);
  ASSERT_TRUE(result.report.success) << result.report.message;
  EXPECT_EQ(result.report.mode, "gps");
  EXPECT_EQ(result.report.cameras.size(), gps.size());
  EXPECT_EQ(result.report.camera_stats.count, gps.size());  // no outliers at 1 m noise
  const double center_error = MeanCenterErrorM(result);
  EXPECT_LT(center_error, 0.99 * sigma_m);  // measured 0.33 m; asserted within 3x
  // Residuals against the GPS are the GPS noise: mean |N(0, s)| = 0.8 s.
  EXPECT_GT(result.report.camera_stats.mean_abs_m.minCoeff(), 0.4 * sigma_m);
  EXPECT_LT(result.report.camera_stats.mean_abs_m.maxCoeff(), 1.3 * sigma_m);
  std::printf("GPS-only: mean camera-centre error %.3f m (GPS sigma %.1f m)\n", center_error, sigma_m);
}

TEST(GeoreferenceWithGps, GrossGpsOutliersAreRejected) {
  const auto& scene = Scene();
  auto gps = testing::GeorefSimulatedGps(scene, "EPSG:32632", 0.5, 4);
  auto it = gps.begin();
  it->second.x() += 0.01;  // ~1 km north
  GeoreferenceOptions options;
  options.gps_sigma_m = 0.5;
  const GeoreferenceResult result = GeoreferenceWithGps(scene.model, gps, options);
  ASSERT_TRUE(result.report.success);
  EXPECT_EQ(result.report.frame.crs, "EPSG:32632");  // automatic UTM zone
  EXPECT_EQ(result.report.camera_stats.count, gps.size() - 1);
  EXPECT_FALSE(result.report.cameras.front().control);
  EXPECT_LT(MeanCenterErrorM(result), 0.5);
}

TEST(GeoreferenceWithGps, TooFewGpsFails) {
  const auto& scene = Scene();
  auto gps = testing::GeorefSimulatedGps(scene, "EPSG:32632", 1.0, 3);
  while (gps.size() > 2) gps.erase(gps.begin());
  const GeoreferenceResult result = GeoreferenceWithGps(scene.model, gps, {});
  EXPECT_FALSE(result.report.success);
  EXPECT_NE(result.report.message.find("at least 3"), std::string::npos);
}

TEST(ComputeResidualStatistics, HandMadeValues) {
  std::vector<PointResidual> r(3);
  r[0].residual_m = {1, -2, 0};
  r[1].residual_m = {-3, 2, 4};
  r[2].residual_m = {100, 100, 100};
  r[0].valid = r[1].valid = true;  // r[2] is not triangulated
  const ResidualStatistics s = ComputeResidualStatistics(r);
  EXPECT_EQ(s.count, 2u);
  EXPECT_EQ(s.max_abs_m, Eigen::Vector3d(3, 2, 4));
  EXPECT_EQ(s.mean_abs_m, Eigen::Vector3d(2, 2, 2));
  EXPECT_NEAR(s.std_abs_m.x(), std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(s.std_abs_m.y(), 0.0, 1e-12);
  EXPECT_NEAR(s.std_abs_m.z(), std::sqrt(8.0), 1e-12);
  EXPECT_NEAR(s.rmse_3d_m, std::sqrt((5.0 + 29.0) / 2), 1e-12);
  EXPECT_EQ(ComputeResidualStatistics({}).count, 0u);
}

TEST(GeoreferenceOptions, CheckNamesField) {
  GeoreferenceOptions options;
  options.gcp_sigma_m = -1;
  EXPECT_NE(InputErrorOf([&] { options.Check(); }).find("gcp_sigma_m"), std::string::npos);
}

TEST(WriteGeoreferenceOutputs, FilesAndMergedReport) {
  const GeoreferenceResult& result = MainResult();
  const std::filesystem::path dir = testing::GeorefTempDir("georef_out");
  {
    std::ofstream existing(dir / "report.json");
    existing << "{\"mapper\": {\"num_images\": 3}}";
  }
  WriteGeoreferenceOutputs(dir.string(), result, ColmapFormat::kText);
  const LocalFrame frame = ReadOffsetFile((dir / "offset.txt").string());
  EXPECT_EQ(frame.crs, "EPSG:32632");
  EXPECT_NEAR((frame.offset - result.report.frame.offset).norm(), 0, 1e-6);
  std::ifstream json_in(dir / "report.json");
  const nlohmann::json report = nlohmann::json::parse(json_in);
  EXPECT_EQ(report["mapper"]["num_images"], 3);
  EXPECT_EQ(report["georef"]["mode"], "gcp");
  EXPECT_EQ(report["georef"]["check_points"].size(), 6u);
  EXPECT_EQ(report["georef"]["accuracy"]["check_points"]["count"], 6);
  std::ifstream csv(dir / "residuals.csv");
  std::string line;
  int rows = 0, checks = 0;
  while (std::getline(csv, line)) {
    ++rows;
    checks += line.find(",check,") != std::string::npos;
  }
  EXPECT_EQ(rows, 1 + 9);
  EXPECT_EQ(checks, 6);
  EXPECT_TRUE(std::filesystem::exists(dir / "accuracy.csv"));
  // The model is in CRS - offset coordinates: it reads back with the same camera centres.
  const Reconstruction model = ReadColmapModel(dir.string());
  for (const auto& [id, image] : result.model.images) {
    EXPECT_NEAR((ProjectionCenter(model.images.at(id).cam_from_world) - ProjectionCenter(image.cam_from_world)).norm(),
                0, 1e-9);
  }
  std::filesystem::remove_all(dir);
}

TEST(ReadOffsetFile, MalformedFails) {
  const std::filesystem::path dir = testing::GeorefTempDir("offset");
  {
    std::ofstream out(dir / "offset.txt");
    out << "EPSG:32632\n1 2\n";
  }
  EXPECT_NE(InputErrorOf([&] { ReadOffsetFile((dir / "offset.txt").string()); }).find("offset.txt:2"),
            std::string::npos);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace psfm
