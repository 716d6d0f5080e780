#include "synth/terrain.h"

#include <cmath>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "core/check.h"
#include "core/random.h"

namespace psfm {
namespace {

TerrainOptions TestOptions() {
  TerrainOptions o;
  o.min_x_m = 0;
  o.min_y_m = 0;
  o.max_x_m = 400;
  o.max_y_m = 300;
  o.seed = 3;
  return o;
}

TEST(MakeTerrain, DeterministicAndSeedDependent) {
  const Terrain a = MakeTerrain(TestOptions());
  const Terrain b = MakeTerrain(TestOptions());
  ASSERT_EQ(a.buildings.size(), b.buildings.size());
  for (size_t i = 0; i < a.buildings.size(); ++i) {
    EXPECT_EQ(a.buildings[i].min_xy, b.buildings[i].min_xy);
    EXPECT_EQ(a.buildings[i].top_z, b.buildings[i].top_z);
  }
  EXPECT_EQ(a.GroundHeight(12.5, 77.25), b.GroundHeight(12.5, 77.25));
  TerrainOptions other = TestOptions();
  other.seed = 4;
  EXPECT_NE(MakeTerrain(other).GroundHeight(12.5, 77.25), a.GroundHeight(12.5, 77.25));
}

TEST(MakeTerrain, ReliefBoundsAndBuildingCoverage) {
  const Terrain t = MakeTerrain(TestOptions());
  double lo = 1e9, hi = -1e9;
  for (double x = -100; x < 500; x += 3)
    for (double y = -100; y < 400; y += 3) {
      const double h = t.GroundHeight(x, y);
      lo = std::min(lo, h);
      hi = std::max(hi, h);
    }
  EXPECT_LE(hi - lo, t.options.relief_m + 1e-9);
  EXPECT_GT(hi - lo, 0.3 * t.options.relief_m);
  EXPECT_LE(hi, t.max_ground_z);
  EXPECT_GE(lo, t.min_ground_z);
  double area = 0;
  for (const auto& b : t.buildings) {
    area += (b.max_xy - b.min_xy).prod();
    EXPECT_GT(b.top_z, t.GroundHeight(b.min_xy.x(), b.min_xy.y()) + 2.9);
    EXPECT_LT(b.base_z, t.GroundHeight(b.min_xy.x(), b.min_xy.y()));
  }
  const double cover = area / (400.0 * 300.0);
  EXPECT_NEAR(cover, t.options.building_density, 0.08);
  // Non-overlapping footprints.
  for (size_t i = 0; i < t.buildings.size(); ++i)
    for (size_t j = i + 1; j < t.buildings.size(); ++j) {
      const auto& a = t.buildings[i];
      const auto& b = t.buildings[j];
      const bool overlap = a.min_xy.x() < b.max_xy.x() && b.min_xy.x() < a.max_xy.x() &&
                           a.min_xy.y() < b.max_xy.y() && b.min_xy.y() < a.max_xy.y();
      EXPECT_FALSE(overlap) << i << " " << j;
    }
}

TEST(TerrainIntersectRay, VerticalRaysHitSurfaceHeight) {
  const Terrain t = MakeTerrain(TestOptions());
  Rng rng = MakeRng(5);
  for (int i = 0; i < 500; ++i) {
    const double x = (rng() % 40000) / 100.0, y = (rng() % 30000) / 100.0;
    const auto hit = t.IntersectRay(Eigen::Vector3d(x, y, 150), Eigen::Vector3d(0, 0, -1));
    ASSERT_TRUE(hit.has_value());
    EXPECT_NEAR(hit->z(), t.SurfaceHeight(x, y), 1e-6);
    EXPECT_NEAR(hit->x(), x, 1e-9);
  }
}

TEST(TerrainIntersectRay, ObliqueRaysLandOnTheSurface) {
  const Terrain t = MakeTerrain(TestOptions());
  Rng rng = MakeRng(6);
  int roofs = 0, walls = 0, ground = 0;
  for (int i = 0; i < 2000; ++i) {
    const Eigen::Vector3d o((rng() % 40000) / 100.0, (rng() % 30000) / 100.0, 100);
    const double az = (rng() % 6283) / 1000.0, tilt = 0.2 + (rng() % 1000) / 1000.0;
    const Eigen::Vector3d d(std::sin(tilt) * std::cos(az), std::sin(tilt) * std::sin(az), -std::cos(tilt));
    const auto hit = t.IntersectRay(o, d);
    ASSERT_TRUE(hit.has_value());
    const Eigen::Vector3d p = *hit;
    // The hit is on the ray and on a surface, and the ray is above the surface before it.
    EXPECT_LT(((p - o).cross(d)).norm(), 1e-6);
    switch (t.KindAt(p)) {
      case SurfaceKind::kRoof: ++roofs; EXPECT_NEAR(p.z(), t.SurfaceHeight(p.x(), p.y()), 1e-6); break;
      case SurfaceKind::kWall: ++walls; break;
      case SurfaceKind::kGround: ++ground; EXPECT_NEAR(p.z(), t.GroundHeight(p.x(), p.y()), 1e-5); break;
    }
    const double len = (p - o).norm();
    for (double s = 0.05; s < 0.999; s += 0.05) {
      const Eigen::Vector3d q = o + s * len * d;
      EXPECT_GE(q.z(), t.SurfaceHeight(q.x(), q.y()) - 1e-6);
    }
  }
  EXPECT_GT(roofs, 100);
  EXPECT_GT(walls, 20);
  EXPECT_GT(ground, 100);
}

TEST(TerrainIntersectRay, UpwardAndDegenerateRaysMiss) {
  const Terrain t = MakeTerrain(TestOptions());
  EXPECT_FALSE(t.IntersectRay(Eigen::Vector3d(10, 10, 100), Eigen::Vector3d(0, 0, 1)).has_value());
  EXPECT_FALSE(t.IntersectRay(Eigen::Vector3d(10, 10, 100), Eigen::Vector3d(0, 0, 0)).has_value());
  EXPECT_FALSE(t.IntersectRay(Eigen::Vector3d(10, 10, -100), Eigen::Vector3d(0, 0, -1)).has_value());
}

TEST(TerrainAlbedo, InRangeDeterministicAndTextured) {
  const Terrain t = MakeTerrain(TestOptions());
  double sum = 0, sum2 = 0;
  int n = 0;
  for (double x = 0; x < 100; x += 0.37)
    for (double y = 0; y < 100; y += 0.41) {
      const Eigen::Vector3d p(x, y, t.SurfaceHeight(x, y));
      const Eigen::Vector3d c = t.Albedo(p);
      ASSERT_TRUE((c.array() >= 0).all() && (c.array() <= 1).all());
      EXPECT_EQ(c, t.Albedo(p));
      const double g = c.mean();
      sum += g;
      sum2 += g * g;
      ++n;
    }
  const double stddev = std::sqrt(sum2 / n - (sum / n) * (sum / n));
  EXPECT_GT(stddev, 0.1);  // high contrast
  // Neighbouring points 0.1 m apart differ: fine detail exists.
  int differ = 0;
  for (int i = 0; i < 100; ++i) {
    const Eigen::Vector3d p(i * 0.9, 50, 0), q(i * 0.9 + 0.1, 50, 0);
    differ += (t.Albedo(p) - t.Albedo(q)).norm() > 1e-3;
  }
  EXPECT_GT(differ, 80);
}

TEST(TerrainOptions, CheckNamesField) {
  TerrainOptions o = TestOptions();
  o.building_density = 2;
  try {
    o.Check();
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("building_density"), std::string::npos);
  }
}

}  // namespace
}  // namespace psfm
