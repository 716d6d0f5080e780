#include "synth/survey.h"

#include <memory>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "core/check.h"
#include "testing/render_fixtures.h"

namespace psfm {
namespace {

using testing::TinySurvey;

TEST(SurveyOptions, CheckNamesTheBadField) {
  SurveyOptions o;
  EXPECT_NO_THROW(o.Check());
  o.image_format = "tif";
  try {
    o.Check();
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("image_format"), std::string::npos);
  }
  o = SurveyOptions();
  o.num_images = 0;
  EXPECT_THROW(o.Check(), InputError);
}

TEST(PlanSurvey, ObliqueRigCoversFiveCamerasWithGroundTruth) {
  SurveyOptions o = TinySurvey("jpg");
  o.flight.rig = RigType::kOblique5;
  o.num_images = 10;
  Survey survey;
  std::unique_ptr<TerrainRenderer> renderer;
  PlanSurvey(o, &survey, &renderer);
  ASSERT_TRUE(renderer != nullptr);
  EXPECT_EQ(survey.plan.images.size() % 5, 0u);
  EXPECT_EQ(survey.ground_truth.images.size(), survey.plan.images.size());
  // The oblique views see the ground (rendered, not sky) in their lower half.
  const PlannedImage& fwd = survey.plan.images[1];
  ASSERT_EQ(fwd.rig_slot, 1);
  const RgbImage im = renderer->Render(survey.camera, fwd.cam_from_world, 1, 2);
  const cv::Mat g = testing::ToGray(im);
  cv::Scalar mean, stddev;
  cv::meanStdDev(g(cv::Rect(0, g.rows / 2, g.cols, g.rows / 2)), mean, stddev);
  EXPECT_GT(stddev[0], 15);
}

}  // namespace
}  // namespace psfm
