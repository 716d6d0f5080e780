#include "tools/report_html.h"

#include <filesystem>
#include <fstream>
#include <regex>

#include <gtest/gtest.h>

#include "core/check.h"
#include "scene/colmap_io.h"

namespace psfm::report {
namespace {

size_t Count(const std::string& text, const std::string& needle) {
  size_t n = 0;
  for (size_t p = text.find(needle); p != std::string::npos; p = text.find(needle, p + 1)) ++n;
  return n;
}

// Four registered images on a line at 10 m spacing, looking down, observing six points.
ReportInputs MakeInputs() {
  ReportInputs in;
  in.model.cameras[1] = Camera::Pinhole(1, 800, 600, 700, 700, 400, 300);
  for (image_t id = 1; id <= 4; ++id) {
    Image im;
    im.image_id = id;
    im.camera_id = 1;
    im.name = "img" + std::to_string(id) + ".jpg";
    im.registered = true;
    // Looking down: camera z axis = world -z (rotation of 180 deg about x).
    im.cam_from_world.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()));
    const Eigen::Vector3d center(10.0 * id, 0, 50);
    im.cam_from_world.translation = -(im.cam_from_world.rotation * center);
    im.points2D.resize(6);
    in.model.images[id] = im;
  }
  for (int k = 0; k < 6; ++k) {
    const Eigen::Vector3d X(8.0 * k, 3.0 * (k % 2), 0);
    std::vector<TrackElement> track;
    for (image_t id = 1; id <= 4; ++id) {
      Image& im = in.model.images[id];
      Eigen::Vector2d uv;
      if (!ProjectToImage(in.model.cameras[1], im.cam_from_world * X, &uv)) ADD_FAILURE() << "setup";
      im.points2D[k].xy = uv + Eigen::Vector2d(0.05 * k, 0);
      track.push_back({id, static_cast<point2D_t>(k)});
    }
    AddPoint3D(&in.model, X, track);
  }
  in.match_graph = {{"edges", nlohmann::json::array()}};
  for (image_t a = 1; a <= 3; ++a)
    in.match_graph["edges"].push_back({{"image_id1", a}, {"image_id2", a + 1}, {"weight", 0.2 * a}});
  in.wcds_images = {2, 3};
  in.clusters = {{1, 2}, {3, 4}};
  in.run = {{"table2", {{"time_s", 12.5}, {"num_images", 5}}},
            {"stages", {{{"name", "extract"}, {"time_s", 2.0}, {"peak_memory_bytes", 1 << 20}},
                        {{"name", "merge"}, {"time_s", 1.0}, {"peak_memory_bytes", 3 << 20}}}},
            {"missing_images", {{{"image_id", 9}, {"reason", "too few matches"}}}},
            {"georef", {{"check_points", {{{"name", "gcp_4"}, {"residual_m", {0.01, -0.02, 0.03}}}}}}}};
  const nlohmann::json prior = {{"focal_px", 1540.0}, {"cx", 799.5}, {"cy", 599.5}, {"k1", 0.0}, {"k2", 0.0}};
  const nlohmann::json final_values = {{"focal_px", 1400.0}, {"cx", 803.5}, {"cy", 597.5}, {"k1", -0.05}, {"k2", 0.02}};
  in.run["intrinsics"] = {{"mode", "self-calibrated"},
                          {"cameras", {{{"camera_id", 1}, {"width", 1600}, {"height", 1200}, {"refined", true},
                                        {"prior", prior}, {"final", final_values}, {"focal_change_percent", -9.09}}}}};
  return in;
}

TEST(RenderReportHtml, EverySectionRendersWithFigures) {
  ReportInputs in = MakeInputs();
  const std::string html = RenderReportHtml(in);
  for (const auto& title : ReportSectionTitles()) EXPECT_NE(html.find("<h2>" + title), std::string::npos) << title;
  EXPECT_EQ(Count(html, "Not available"), 0u);
  EXPECT_NE(html.find("<td>1540.00</td><td>1400.00</td><td>-9.09 %</td>"), std::string::npos);
  // 2 stage charts + 2 graph drawings + top view + 2 error charts + 3 check-point charts.
  EXPECT_EQ(Count(html, "<svg"), 10u);
  // Graph drawings: one circle per image in each; the top view adds one per camera.
  EXPECT_EQ(Count(html, "<title>image "), 8u);
  EXPECT_EQ(Count(html, "fill=\"#d62728\" stroke=\"#222\""), 2u);  // the two WCDS images
  EXPECT_NE(html.find("image 9<"), std::string::npos);
  EXPECT_NE(html.find("12.5 s"), std::string::npos);
  EXPECT_NE(html.find("too few matches"), std::string::npos);
  // Self-contained: no URL of any scheme (http, https, protocol-relative //host, file) other
  // than the SVG namespace URI, and nothing loaded from elsewhere.
  EXPECT_EQ(Count(html, "://"), Count(html, "http://www.w3.org/2000/svg")) << "a URL other than the SVG namespace";
  for (const char* external : {"src=\"//", "href=\"//", "<script src", "<link ", "@import", "url(http", "url(//"})
    EXPECT_EQ(html.find(external), std::string::npos) << external;
}

TEST(RenderReportHtml, MergeFailuresAreExplained) {
  ReportInputs in = MakeInputs();
  in.run["merge"] = {
      {"merges", {{{"cluster", "cluster_001"}, {"round", 0}, {"common_points", 812}, {"inliers", 640}, {"rms_error_px", 0.61}}}},
      {"unmerged_details",
       {{"cluster_002",
         {{"reason", "4 similarity inliers < 12 (at 14.4 px: 230 inliers)"}, {"common_points", 301},
          {"similarity_inliers", 4}, {"median_error_px", 7.25}}}}},
      {"resected_images", {7, 8}},
      {"retry_rounds", 1}};
  const std::string html = RenderReportHtml(in);
  EXPECT_NE(html.find("<h3>Cluster merging</h3>"), std::string::npos);
  EXPECT_NE(html.find("<td>cluster_001</td><td>merged (round 0)</td><td>812</td><td>640</td>"), std::string::npos);
  EXPECT_NE(html.find("<td>cluster_002</td><td><b>not merged</b></td><td>301</td><td>4</td><td>median 7.25</td>"),
            std::string::npos);
  EXPECT_NE(html.find("4 similarity inliers &lt; 12 (at 14.4 px: 230 inliers)"), std::string::npos);
  EXPECT_NE(html.find("2 images registered afterwards by resection"), std::string::npos);
  EXPECT_NE(html.find("1 merge retries after resection"), std::string::npos);
  EXPECT_EQ(RenderReportHtml(MakeInputs()).find("Cluster merging"), std::string::npos);  // no merge: no table
}

TEST(RenderReportHtml, MissingPiecesAreMarked) {
  ReportInputs in;
  const std::string html = RenderReportHtml(in);
  EXPECT_GE(Count(html, "Not available"), 5u);
  EXPECT_NE(html.find("No GCPs were used"), std::string::npos);
}

TEST(LoadReportInputs, ReadsAnOutputFolder) {
  const auto dir = std::filesystem::temp_directory_path() / "psfm_report_test";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir / "sparse");
  ReportInputs in = MakeInputs();
  WriteColmapModel(in.model, (dir / "sparse").string());
  std::ofstream(dir / "report.json") << in.run.dump();
  std::ofstream(dir / "match_graph.json") << in.match_graph.dump();
  std::ofstream(dir / "wcds.json") << nlohmann::json{{"image_ids", {2, 3}}}.dump();
  std::ofstream(dir / "clusters.json")
      << nlohmann::json{{"clusters", {{{"id", 0}, {"image_ids", {1, 2}}}, {{"id", 1}, {"image_ids", {3, 4}}}}}}.dump();
  const ReportInputs loaded = LoadReportInputs(dir.string());
  EXPECT_EQ(loaded.model.images.size(), 4u);
  EXPECT_EQ(loaded.model.points3D.size(), 6u);
  EXPECT_EQ(loaded.wcds_images, (std::vector<image_t>{2, 3}));
  ASSERT_EQ(loaded.clusters.size(), 2u);
  EXPECT_EQ(loaded.clusters[1], (std::vector<image_t>{3, 4}));
  const std::string path = WriteReportHtml(dir.string(), loaded);
  EXPECT_TRUE(std::filesystem::exists(path));
  EXPECT_FALSE(std::filesystem::exists(dir / ".report.html.tmp"));
  std::ofstream(dir / "wcds.json") << "{ not json";
  EXPECT_THROW(LoadReportInputs(dir.string()), InputError);
  std::filesystem::remove_all(dir);
}

// A control point flagged by geo-referencing is named, with its residual, in the GCP section.
TEST(RenderReportHtml, ShowsFlaggedControlPoints) {
  ReportInputs in = MakeInputs();
  in.run["georef"]["refit_without_flagged"] = true;
  in.run["georef"]["control_points"] = {{{"name", "gcp_1"}, {"flagged", false}, {"residual_m", {0.01, 0, 0}}},
                                        {{"name", "gcp_9"}, {"flagged", true}, {"residual_m", {30.0, 40.0, 0.0}}}};
  const std::string html = RenderReportHtml(in);
  EXPECT_EQ(Count(html, "Control points flagged as outliers"), 1u);
  EXPECT_NE(html.find("<td>gcp_9</td><td>50.000</td>"), std::string::npos);
  EXPECT_EQ(html.find("<td>gcp_1</td>"), std::string::npos);
  EXPECT_NE(html.find("left out of the adjustment"), std::string::npos);
  in.run["georef"]["control_points"][1]["flagged"] = false;
  EXPECT_EQ(Count(RenderReportHtml(in), "flagged as outliers"), 0u);
}

}  // namespace
}  // namespace psfm::report
