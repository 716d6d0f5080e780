#include "parallel/job_plan.h"

#include <algorithm>

#include <gtest/gtest.h>

#include "features/database.h"
#include "parallel/pipeline.h"
#include "testing/parallel_workspace.h"

namespace psfm {
namespace {

TEST(PlanJobImages, IsolatedImagesGoToNoJob) {
  // 0-1-2-3 a chain, 4 and 5 without edges (vertex v is image v + 1).
  const MatchGraph g = MakeGraphFromEdges(6, {{{0, 1}, 0.9}, {{1, 2}, 0.9}, {{2, 3}, 0.9}});
  const WcdsResult wcds = ExtractWcds(g, WcdsOptions());
  ASSERT_EQ(wcds.vertices, (std::vector<int>{1, 2, 4, 5}));  // an isolated vertex dominates itself
  NormalizedCutOptions nc;
  nc.cluster_size = 2;
  const ClusteringResult clusters = NormalizedCutClustering(g, nc);
  ASSERT_EQ(clusters.clusters.size(), 4u);  // {0, 1}, {2, 3}, {4}, {5}
  const JobPlan plan = PlanJobImages(g, wcds, clusters);
  EXPECT_EQ(plan.wcds_images, (std::vector<image_t>{2, 3}));
  ASSERT_EQ(plan.clusters.size(), 2u);
  EXPECT_EQ(plan.clusters[0], (std::vector<image_t>{1, 2}));
  EXPECT_EQ(plan.clusters[1], (std::vector<image_t>{3, 4}));
  EXPECT_EQ(plan.resection_only, (std::vector<image_t>{5, 6}));
}

// A global model too small to self-calibrate grows by the strongest edge leaving it (Prim),
// ties to the lower vertex, within its connected component; 0 keeps the WCDS as it is.
TEST(PlanJobImages, SmallWcdsGrowsByTheStrongestEdges) {
  // A hub 0 with spokes of falling weight, a chain 4-5-6 behind spoke 4, and a separate pair 7-8.
  const MatchGraph g = MakeGraphFromEdges(
      9, {{{0, 1}, 0.6}, {{0, 2}, 0.8}, {{0, 3}, 0.5}, {{0, 4}, 0.7}, {{4, 5}, 0.9}, {{5, 6}, 0.5}, {{2, 3}, 0.5},
          {{7, 8}, 0.9}});
  WcdsResult wcds;
  wcds.vertices = {0};
  ClusteringResult clusters;
  clusters.clusters = {{0, 1, 2, 3, 4, 5, 6}, {7, 8}};
  const JobPlan plain = PlanJobImages(g, wcds, clusters);
  EXPECT_EQ(plain.wcds_images, (std::vector<image_t>{1}));
  EXPECT_EQ(plain.num_wcds_extension, 0u);
  // 0.8 to 2, 0.7 to 4, then 4-5's 0.9, then 0-1's 0.6: 3's 0.5 ties with 5-6's 0.5, and 3 < 6.
  const JobPlan grown = PlanJobImages(g, wcds, clusters, 6);
  EXPECT_EQ(grown.wcds_images, (std::vector<image_t>{1, 2, 3, 4, 5, 6}));  // vertices 0-5
  EXPECT_EQ(grown.num_wcds_extension, 5u);
  EXPECT_EQ(grown.clusters, plain.clusters);
  // Never beyond the component: 7 and 8 are not reachable from 0.
  const JobPlan all = PlanJobImages(g, wcds, clusters, 100);
  EXPECT_EQ(all.wcds_images, (std::vector<image_t>{1, 2, 3, 4, 5, 6, 7}));
  EXPECT_EQ(all.num_wcds_extension, 6u);
}

// End to end: one image of a synthetic block keeps only 40 inliers per pair (below the graph's
// 50), so it has no match-graph edge: it is in no job and is resected into the merged model.
TEST(PlanJobImages, ImageWithoutGraphEdgeIsResectedAfterMerging) {
  SyntheticBlockOptions options;
  options.num_images = 40;
  options.points_per_image = 400;
  options.seed = 3;
  const testing::ParallelWorkspace ws = testing::MakeParallelWorkspace(options, "job_plan");
  image_t weak = 0;
  size_t weakened = 0;
  {
    Database db(ws.database_path, true);
    const std::vector<ImageRecord> images = db.ReadAllImages();
    weak = images[images.size() / 2].image_id;
    for (const ImageRecord& other : images) {
      if (other.image_id == weak) continue;
      std::optional<TwoViewGeometryRecord> tvg = db.ReadTwoViewGeometry(weak, other.image_id);
      if (!tvg || tvg->inliers.size() <= 40) continue;
      tvg->inliers.resize(40);
      db.WriteTwoViewGeometry(weak, other.image_id, *tvg);
      ++weakened;
    }
  }
  ASSERT_GE(weakened, 4u);
  PipelineOptions o;
  o.database_path = ws.database_path;
  o.output_dir = ws.dir + "/out";
  o.clustering.cluster_size = 20;
  o.num_threads = 2;
  o.seed = 1;
  Reconstruction model;
  const PipelineReport r = RunReconstructionPipeline(o, &model);
  ASSERT_TRUE(r.success) << r.message;
  EXPECT_EQ(r.resection_only, std::vector<image_t>{weak});
  size_t in_clusters = 0;
  for (size_t size : r.cluster_sizes) {
    EXPECT_GE(size, 2u);  // no cluster of one
    in_clusters += size;
  }
  EXPECT_EQ(in_clusters, r.num_images - 1);  // every image but the weak one
  const auto& resected = r.merge.register_remaining.registered;
  EXPECT_NE(std::find(resected.begin(), resected.end(), weak), resected.end());
  ASSERT_TRUE(model.images.count(weak));
  EXPECT_TRUE(model.images.at(weak).registered);
  EXPECT_EQ(r.ToJson().at("resection_only_images"), nlohmann::json::array({weak}));
  testing::RemoveParallelWorkspace(ws);
}

}  // namespace
}  // namespace psfm
