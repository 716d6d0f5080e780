#include "parallel/match_graph.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include <unistd.h>

#include "core/check.h"

namespace psfm {
namespace {

namespace fs = std::filesystem;

std::vector<MatchGraphVertex> Vertices(int n) {
  std::vector<MatchGraphVertex> v;
  for (int i = 1; i <= n; ++i) v.push_back({static_cast<image_t>(i), "img" + std::to_string(i) + ".jpg"});
  return v;
}

TEST(BuildMatchGraph, WeightsExactOnHandMadePairs) {
  // (1,2): 100 inliers, hulls 50 + 30 over areas 100 + 100;  (1,3): 60 inliers, hulls 20 + 20 over
  // 100 + 300;  (2,3): 10 inliers, below the limit of 50.
  const std::vector<PairOverlap> pairs = {{1, 2, 100, 50, 30, 100, 100}, {1, 3, 60, 20, 20, 100, 300},
                                          {2, 3, 10, 90, 90, 100, 100}};
  const MatchGraph g = BuildMatchGraph(Vertices(3), pairs, {});
  ASSERT_EQ(g.edges.size(), 2u);
  EXPECT_EQ(g.max_num_inliers, 100);
  const MatchGraphEdge& e12 = g.edges[0];
  EXPECT_EQ(e12.v1, 0);
  EXPECT_EQ(e12.v2, 1);
  EXPECT_DOUBLE_EQ(e12.w_inlier, 1.0);
  EXPECT_DOUBLE_EQ(e12.w_overlap, 0.4);
  EXPECT_DOUBLE_EQ(e12.weight, 0.7);
  const MatchGraphEdge& e13 = g.edges[1];
  EXPECT_EQ(e13.v2, 2);
  EXPECT_DOUBLE_EQ(e13.w_inlier, std::log(60.0) / std::log(100.0));
  EXPECT_DOUBLE_EQ(e13.w_overlap, 0.1);
  EXPECT_DOUBLE_EQ(e13.weight, 0.5 * std::log(60.0) / std::log(100.0) + 0.05);
  // R_ew = 1: inlier term only; the lower limit keeps (2,3).
  MatchGraphOptions o;
  o.edge_weight_ratio = 1.0;
  o.min_num_inliers = 5;
  const MatchGraph g2 = BuildMatchGraph(Vertices(3), pairs, o);
  ASSERT_EQ(g2.edges.size(), 3u);
  EXPECT_DOUBLE_EQ(g2.edges[2].weight, std::log(10.0) / std::log(100.0));
  EXPECT_DOUBLE_EQ(g2.WeightedDegree(0), 1.0 + std::log(60.0) / std::log(100.0));
}

TEST(BuildMatchGraph, PairsUnderTheLimitDroppedAndComponentsReported) {
  // 1-2 strong, 3-4 strong, 2-3 weak (49 < 50), 5 isolated.
  const std::vector<PairOverlap> pairs = {{1, 2, 200, 1, 1, 2, 2}, {3, 4, 80, 1, 1, 2, 2}, {2, 3, 49, 1, 1, 2, 2}};
  const MatchGraph g = BuildMatchGraph(Vertices(5), pairs, {});
  EXPECT_EQ(g.edges.size(), 2u);
  const auto components = ConnectedComponents(g);
  ASSERT_EQ(components.size(), 3u);
  EXPECT_EQ(components[0], (std::vector<int>{0, 1}));
  EXPECT_EQ(components[1], (std::vector<int>{2, 3}));
  EXPECT_EQ(components[2], (std::vector<int>{4}));
  const nlohmann::json j = MatchGraphToJson(g);
  ASSERT_EQ(j["components"].size(), 3u);
  EXPECT_EQ(j["components"][1], nlohmann::json({3, 4}));
  EXPECT_EQ(j["edges"][0]["inliers"], 200);
  EXPECT_EQ(j["vertices"][4]["name"], "img5.jpg");
  const std::string graphml = MatchGraphToGraphML(g);
  EXPECT_NE(graphml.find("<edge source=\"3\" target=\"4\">"), std::string::npos);
  EXPECT_EQ(graphml.find("target=\"3\""), std::string::npos);
}

TEST(BuildMatchGraph, UnknownImagesIgnoredAndBadOptionsThrow) {
  const MatchGraph g = BuildMatchGraph(Vertices(2), {{1, 9, 100, 1, 1, 1, 1}}, {});
  EXPECT_TRUE(g.edges.empty());
  EXPECT_EQ(g.VertexOf(2), 1);
  EXPECT_EQ(g.VertexOf(9), -1);
  MatchGraphOptions o;
  o.edge_weight_ratio = 1.5;
  EXPECT_THROW(o.Check(), InputError);
  o = {};
  o.min_num_inliers = 0;
  EXPECT_THROW(o.Check(), InputError);
}

TEST(LoadMatchGraph, HullsFromDatabase) {
  const fs::path dir = fs::temp_directory_path() / ("psfm_match_graph_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  {
    Database db((dir / "db.sqlite").string());
    const camera_t cam = db.WriteCamera(Camera::Pinhole(kInvalidCameraId, 100, 50, 80, 80, 50, 25));
    std::vector<image_t> ids;
    for (int i = 0; i < 3; ++i) {
      ImageRecord r;
      r.name = "im" + std::to_string(i) + ".png";
      r.camera_id = cam;
      ids.push_back(db.WriteImage(r));
    }
    // 60 keypoints; the first four are the corners of a 20 x 10 rectangle, the rest inside.
    std::vector<Keypoint> kps;
    kps.push_back({10, 10, 1, 0});
    kps.push_back({30, 10, 1, 0});
    kps.push_back({30, 20, 1, 0});
    kps.push_back({10, 20, 1, 0});
    for (int k = 0; k < 56; ++k) kps.push_back({15 + 0.1f * k, 15, 1, 0});
    for (image_t id : ids) db.WriteKeypoints(id, kps);
    TwoViewGeometryRecord geometry;
    geometry.config = TwoViewConfig::kCalibrated;
    for (point2D_t k = 0; k < 60; ++k) geometry.inliers.push_back({k, k});
    db.WriteTwoViewGeometry(ids[0], ids[1], geometry);
    geometry.inliers.resize(30);  // under the limit
    db.WriteTwoViewGeometry(ids[1], ids[2], geometry);
  }
  Database db((dir / "db.sqlite").string(), true);
  const MatchGraph g = LoadMatchGraph(db, {});
  ASSERT_EQ(g.NumVertices(), 3u);
  ASSERT_EQ(g.edges.size(), 1u);
  EXPECT_EQ(g.edges[0].num_inliers, 60);
  EXPECT_DOUBLE_EQ(g.edges[0].w_overlap, (200.0 + 200.0) / (5000.0 + 5000.0));
  EXPECT_DOUBLE_EQ(g.edges[0].weight, 0.5 + 0.5 * 0.04);
  EXPECT_EQ(g.vertices[2].name, "im2.png");
  fs::remove_all(dir);
}

}  // namespace
}  // namespace psfm
