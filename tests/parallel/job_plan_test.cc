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
