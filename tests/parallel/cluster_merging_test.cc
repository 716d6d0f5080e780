// MergeClusters (cluster_merging.cc): the start without a global model, progress, and the
// reasons given for missing images. Alignment and fusion: merging_test.cc.
#include <map>
#include <string>
#include <utility>

#include <gtest/gtest.h>

#include "parallel/merging.h"
#include "testing/parallel_scene.h"

namespace psfm {
namespace {

using testing::MaxCenterDistance;
using testing::SubModel;

Sim3d Moved() {
  Sim3d t;
  t.scale = 0.4;
  t.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(-1.1, Eigen::Vector3d(0.3, -1, 2).normalized()));
  t.translation = Eigen::Vector3d(-7, 2, 30);
  return t;
}

Reconstruction MovedSubModel(const Reconstruction& gt, const std::vector<image_t>& ids) {
  Reconstruction rec = SubModel(gt, ids);
  TransformReconstruction(Moved(), &rec);
  return rec;
}

MergeOptions FastOptions() {
  MergeOptions options;
  options.final_bundle_adjustment = false;
  return options;
}

// 4 x 3 grid of images 1..12 (row by row), 20 m apart.
const testing::ParallelScene& Scene() {
  static const testing::ParallelScene scene = testing::MakeParallelScene({});
  return scene;
}

TEST(MergeClusters, EmptyGlobalModelStartsFromTheLargestCluster) {
  const Reconstruction& gt = Scene().ground_truth;
  const InMemoryMatchSource matches(Scene().input);
  std::vector<ClusterModel> clusters = {{"small", MovedSubModel(gt, {3, 4, 7, 8})},
                                        {"large", SubModel(gt, {1, 2, 5, 6, 9, 10, 11, 12})}};
  Reconstruction merged;
  const MergeReport report =
      MergeClusters(matches, Reconstruction{}, clusters, RegisteredImageIds(gt), {}, FastOptions(), &merged);
  ASSERT_TRUE(report.success);
  EXPECT_NE(report.message.find("started from large"), std::string::npos) << report.message;
  ASSERT_EQ(report.merges.size(), 1u);
  EXPECT_EQ(report.merges[0].name, "small");
  EXPECT_NEAR(report.merges[0].ref_from_source.scale, 1 / 0.4, 1e-6);
  EXPECT_EQ(NumRegisteredImages(merged), 12u);
  // The result is in the frame of the start model (here the truth's).
  EXPECT_LT(MaxCenterDistance(merged, gt), 1e-6);
  EXPECT_TRUE(report.missing.empty());
}

TEST(MergeClusters, ReportsProgressOfEveryStage) {
  const Reconstruction& gt = Scene().ground_truth;
  const InMemoryMatchSource matches(Scene().input);
  std::map<std::string, std::pair<size_t, size_t>> last;
  std::map<std::string, size_t> calls;
  const ProgressCallback record = [&](const std::string& stage, size_t done, size_t total) {
    last[stage] = {done, total};
    ++calls[stage];
  };
  Reconstruction merged;
  const MergeReport report =
      MergeClusters(matches, SubModel(gt, {1, 5, 9}),
                    {{"a", MovedSubModel(gt, {2, 6, 10})}, {"b", MovedSubModel(gt, {3, 7, 11})}},
                    RegisteredImageIds(gt), {}, FastOptions(), &merged, record);
  EXPECT_EQ(report.merges.size(), 2u);
  EXPECT_EQ(last["merge"], std::make_pair(size_t{2}, size_t{2}));
  EXPECT_EQ(calls["merge"], 3u);  // 0/2, 1/2, 2/2
  // Column 4 (4, 8, 12) is in no cluster: the resection stage tries it.
  EXPECT_EQ(last["resection"], std::make_pair(size_t{3}, size_t{3}));
  EXPECT_EQ(report.register_remaining.registered.size(), 3u);
  EXPECT_EQ(NumRegisteredImages(merged), 12u);
}

TEST(MergeClusters, MissingImagesCarryTheJobsReasons) {
  const Reconstruction& gt = Scene().ground_truth;
  const InMemoryMatchSource matches(Scene().input);
  MergeOptions options = FastOptions();
  options.resect_unregistered = false;
  Reconstruction merged;
  const MergeReport report = MergeClusters(matches, SubModel(gt, {1, 2, 5, 6, 9, 10}),
                                           {{"right", MovedSubModel(gt, {3, 7, 11})}}, RegisteredImageIds(gt),
                                           {{4, "too few matches"}}, options, &merged);
  ASSERT_EQ(report.merges.size(), 1u);
  EXPECT_EQ(NumRegisteredImages(merged), 9u);
  // 4, 8 and 12 are in no model: 4 with the reason its job gave, the others without one.
  ASSERT_EQ(report.missing.size(), 3u);
  EXPECT_EQ(report.missing.at(4), "not registered by its job (too few matches)");
  EXPECT_EQ(report.missing.at(8), "not registered by its job");
  EXPECT_EQ(report.missing.at(12), "not registered by its job");
}

TEST(MergeClusters, FinalBundleAdjustmentRuns) {
  const Reconstruction& gt = Scene().ground_truth;
  const InMemoryMatchSource matches(Scene().input);
  Reconstruction merged;
  const MergeReport report = MergeClusters(matches, SubModel(gt, {1, 2, 5, 6, 9, 10}),
                                           {{"right", MovedSubModel(gt, {3, 4, 7, 8, 11, 12})}},
                                           RegisteredImageIds(gt), {}, MergeOptions{}, &merged);
  ASSERT_TRUE(report.success);
  EXPECT_TRUE(report.final_ba.success);
  EXPECT_LE(report.final_ba.final_rmse_px, report.final_ba.initial_rmse_px + 1e-9);
  EXPECT_LT(report.final_ba.final_rmse_px, 1e-3);  // exact observations
  EXPECT_LT(MaxCenterDistance(merged, gt), 1e-3);
}

}  // namespace
}  // namespace psfm
