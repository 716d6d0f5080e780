#include "synth/overlap.h"

#include <cmath>
#include <memory>

#include <gtest/gtest.h>

#include "testing/render_fixtures.h"

namespace psfm {
namespace {

// A flat, building-free survey flown without jitter: the footprint overlaps are the plan's.
SurveyOptions FlatSurvey() {
  SurveyOptions o = testing::TinySurvey("jpg");
  o.num_images = 24;
  o.terrain.relief_m = 0;
  o.terrain.building_density = 0;
  o.flight.pose_jitter_deg = 0;
  o.flight.position_jitter_m = 0;
  o.distortion = false;
  return o;
}

TEST(RenderedOverlap, FlatSurveyGivesThePlannedOverlaps) {
  const SurveyOptions o = FlatSurvey();
  Survey survey;
  std::unique_ptr<TerrainRenderer> renderer;
  PlanSurvey(o, &survey, &renderer);
  const auto& images = survey.plan.images;
  ASSERT_GE(images.size(), 12u);
  // An image sees all of its own footprint.
  EXPECT_DOUBLE_EQ(RenderedOverlap(survey, *renderer, 0, 0), 1.0);
  int forward = 0, side = 0;
  for (size_t i = 0; i < images.size(); ++i) {
    for (size_t j = 0; j < images.size(); ++j) {
      const double ov = RenderedOverlap(survey, *renderer, i, j);
      if (images[i].strip == images[j].strip && std::abs(images[i].station - images[j].station) == 1) {
        // 16 x 12 grid: the share is quantised to 1/16 or 1/12 of the footprint.
        EXPECT_NEAR(ov, o.flight.forward_overlap, 0.09) << i << " " << j;
        ++forward;
      }
      if (images[i].station == images[j].station && std::abs(images[i].strip - images[j].strip) == 1) {
        EXPECT_NEAR(ov, o.flight.side_overlap, 0.09) << i << " " << j;
        ++side;
      }
    }
  }
  EXPECT_GT(forward, 0);
  EXPECT_GT(side, 0);
}

TEST(OverlappingPairs, ListsEveryPairAboveTheThresholdIndependentOfThreads) {
  const SurveyOptions o = FlatSurvey();
  Survey survey;
  std::unique_ptr<TerrainRenderer> renderer;
  PlanSurvey(o, &survey, &renderer);
  const size_t n = survey.plan.images.size();
  const std::vector<OverlapPair> pairs = OverlappingPairs(survey, *renderer, 0.3, 2);
  // Same as the naive all-pairs loop (no footprint pruning).
  std::vector<OverlapPair> naive;
  for (size_t i = 0; i < n; ++i) {
    for (size_t j = i + 1; j < n; ++j) {
      const double ov =
          0.5 * (RenderedOverlap(survey, *renderer, i, j) + RenderedOverlap(survey, *renderer, j, i));
      if (ov >= 0.3) naive.push_back({i, j, ov});
    }
  }
  ASSERT_EQ(pairs.size(), naive.size());
  for (size_t k = 0; k < pairs.size(); ++k) {
    EXPECT_EQ(pairs[k].i, naive[k].i);
    EXPECT_EQ(pairs[k].j, naive[k].j);
    EXPECT_DOUBLE_EQ(pairs[k].overlap, naive[k].overlap);
  }
  EXPECT_GT(pairs.size(), n);  // each image overlaps several others
  const std::vector<OverlapPair> one = OverlappingPairs(survey, *renderer, 0.3, 1);
  ASSERT_EQ(one.size(), pairs.size());
  for (size_t k = 0; k < one.size(); ++k) EXPECT_EQ(one[k].overlap, pairs[k].overlap);
}

}  // namespace
}  // namespace psfm
