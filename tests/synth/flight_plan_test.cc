#include "synth/flight_plan.h"

#include <cmath>
#include <set>

#include <gtest/gtest.h>

#include "core/check.h"

namespace psfm {
namespace {

double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180 / M_PI;
}

TEST(PlanFlight, NadirLawnmowerGeometry) {
  FlightPlanOptions o;
  o.pose_jitter_deg = 0;
  o.position_jitter_m = 0;
  const FlightPlan plan = PlanFlight(o);
  EXPECT_NEAR(plan.footprint_along_m, 1600 * 100 / 1400.0, 1e-9);
  EXPECT_NEAR(plan.forward_base_m, plan.footprint_along_m * 0.2, 1e-9);
  EXPECT_NEAR(plan.side_base_m, plan.footprint_across_m * 0.3, 1e-9);
  ASSERT_EQ(plan.images.size(), static_cast<size_t>(plan.num_strips * plan.stations_per_strip));
  std::set<std::string> names;
  for (const auto& im : plan.images) {
    names.insert(im.name);
    const Eigen::Vector3d c = ProjectionCenter(im.cam_from_world);
    EXPECT_NEAR(c.z(), 100, 1e-9);
    EXPECT_NEAR(c.y(), im.strip * plan.side_base_m, 1e-9);
    EXPECT_NEAR(c.x(), im.station * plan.forward_base_m, 1e-9);
    // Optical axis straight down; image x along track (east on even strips, west on odd).
    const Eigen::Matrix3d r = im.cam_from_world.rotation.toRotationMatrix();
    EXPECT_NEAR((r.row(2).transpose() - Eigen::Vector3d(0, 0, -1)).norm(), 0, 1e-12);
    EXPECT_NEAR(r(0, 0), im.strip % 2 == 0 ? 1 : -1, 1e-12);
    // The point below the camera projects to the principal point.
    const Eigen::Vector3d below = im.cam_from_world * Eigen::Vector3d(c.x(), c.y(), 0);
    EXPECT_NEAR(below.x(), 0, 1e-9);
    EXPECT_NEAR(below.z(), 100, 1e-9);
  }
  EXPECT_EQ(names.size(), plan.images.size());
  EXPECT_EQ(plan.images[0].name, "img00000_c0.jpg");
}

TEST(PlanFlight, ObliqueRigTilts) {
  FlightPlanOptions o;
  o.rig = RigType::kOblique5;
  o.pose_jitter_deg = 0;
  const FlightPlan plan = PlanFlight(o);
  ASSERT_EQ(plan.num_rig_slots, 5);
  ASSERT_EQ(plan.images.size() % 5, 0u);
  for (size_t i = 0; i < plan.images.size(); i += 5) {
    const Eigen::Vector3d c0 = ProjectionCenter(plan.images[i].cam_from_world);
    for (int s = 0; s < 5; ++s) {
      const auto& im = plan.images[i + s];
      EXPECT_EQ(im.rig_slot, s);
      EXPECT_NEAR((ProjectionCenter(im.cam_from_world) - c0).norm(), 0, 1e-9);
      const Eigen::Vector3d axis = im.cam_from_world.rotation.inverse() * Eigen::Vector3d::UnitZ();
      EXPECT_NEAR(AngleDeg(axis, Eigen::Vector3d(0, 0, -1)), s == 0 ? 0 : 45, 1e-9);
    }
    // Forward camera looks along the heading (east on even strips).
    const auto& fwd = plan.images[i + 1];
    const Eigen::Vector3d axis = fwd.cam_from_world.rotation.inverse() * Eigen::Vector3d::UnitZ();
    EXPECT_GT(axis.x() * (fwd.strip % 2 == 0 ? 1 : -1), 0.7);
  }
}

TEST(PlanFlight, JitterIsSeededAndBounded) {
  FlightPlanOptions o;
  const FlightPlan a = PlanFlight(o), b = PlanFlight(o);
  o.seed = 2;
  const FlightPlan c = PlanFlight(o);
  ASSERT_EQ(a.images.size(), c.images.size());
  double max_dev = 0;
  for (size_t i = 0; i < a.images.size(); ++i) {
    EXPECT_EQ(a.images[i].cam_from_world.translation, b.images[i].cam_from_world.translation);
    EXPECT_NE(a.images[i].cam_from_world.translation, c.images[i].cam_from_world.translation);
    const Eigen::Vector3d axis = a.images[i].cam_from_world.rotation.inverse() * Eigen::Vector3d::UnitZ();
    max_dev = std::max(max_dev, AngleDeg(axis, Eigen::Vector3d(0, 0, -1)));
  }
  EXPECT_GT(max_dev, 0.5);
  EXPECT_LT(max_dev, 15);
}

TEST(FitExtentToImageCount, ApproximatesCount) {
  for (RigType rig : {RigType::kNadir, RigType::kOblique5}) {
    for (int n : {20, 250, 1000}) {
      FlightPlanOptions o;
      o.rig = rig;
      FitExtentToImageCount(n, &o);
      const FlightPlan plan = PlanFlight(o);
      EXPECT_NEAR(static_cast<double>(plan.images.size()), n, 0.25 * n + 2 * NumRigSlots(rig)) << n;
    }
  }
}

TEST(FlightPlanOptions, CheckNamesField) {
  FlightPlanOptions o;
  o.forward_overlap = 1.0;
  EXPECT_THROW(o.Check(), InputError);
  try {
    o.Check();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("forward_overlap"), std::string::npos);
  }
}

}  // namespace
}  // namespace psfm
