// The renderer's cached scene: the height grid, the ray caster against the terrain's own
// surface, and the baked texture (through a painted marker).
#include "synth/render_scene.h"

#include <cmath>

#include <gtest/gtest.h>

#include "core/random.h"
#include "testing/render_fixtures.h"

namespace psfm::render_internal {
namespace {

// 3 x 2 nodes, cell 2 m, from (10, 20): z = x-index + 10 * y-index.
HeightGrid HandMadeGrid() {
  HeightGrid g;
  g.x0 = 10, g.y0 = 20, g.cell = 2, g.nx = 3, g.ny = 2;
  g.z = {0, 1, 2, 10, 11, 12};
  return g;
}

TEST(HeightGrid, BilinearIsExactOnAHandMadeGrid) {
  const HeightGrid g = HandMadeGrid();
  EXPECT_DOUBLE_EQ(g.Bilinear(10, 20), 0);
  EXPECT_DOUBLE_EQ(g.Bilinear(14, 22), 12);
  EXPECT_DOUBLE_EQ(g.Bilinear(11, 21), 5.5);       // centre of the first cell: mean of 0, 1, 10, 11
  EXPECT_DOUBLE_EQ(g.Bilinear(13.5, 20.5), 1.75 + 2.5);
  // Outside the grid the nearest edge value holds.
  EXPECT_DOUBLE_EQ(g.Bilinear(0, 0), 0);
  EXPECT_DOUBLE_EQ(g.Bilinear(100, 100), 12);
  Eigen::Vector2d gradient;
  EXPECT_DOUBLE_EQ(g.Bilinear(11, 21, &gradient), 5.5);
  EXPECT_DOUBLE_EQ(gradient.x(), 0.5);  // 1 per 2 m
  EXPECT_DOUBLE_EQ(gradient.y(), 5.0);  // 10 per 2 m
}

class SceneTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    terrain_ = new Terrain(testing::MakeTestTerrain(0, 0, 128, 128, 12, 0.3, 5));
    RenderOptions options;
    options.texel_m = 0.05;
    options.num_threads = 1;
    scene_ = new Scene(*terrain_, {{Eigen::Vector2d(20.5, 20.5), 2.0}}, options);
  }
  static void TearDownTestSuite() {
    delete scene_;
    delete terrain_;
  }
  static Terrain* terrain_;
  static Scene* scene_;
};
Terrain* SceneTest::terrain_ = nullptr;
Scene* SceneTest::scene_ = nullptr;

TEST_F(SceneTest, HeightGridSamplesTheTerrain) {
  const HeightGrid& g = scene_->heights();
  EXPECT_EQ(g.cell, 0.5);
  EXPECT_EQ(g.nx, 257);
  EXPECT_EQ(g.ny, 257);
  for (int j = 0; j < g.ny; j += 37)
    for (int i = 0; i < g.nx; i += 41)
      EXPECT_DOUBLE_EQ(g.z[j * g.nx + i], terrain_->GroundHeight(g.x0 + i * g.cell, g.y0 + j * g.cell));
}

// Random rays from 80 m up, up to 55 deg off nadir: the hit lies on the ray, on the terrain's
// surface (ground, roof or wall), and nothing of the surface is above the ray before it.
TEST_F(SceneTest, RaysHitTheTerrainSurface) {
  Rng rng = MakeRng(3);
  std::uniform_real_distribution<double> xy(25, 103), angle(0, 0.96), azimuth(0, 2 * 3.14159265358979);
  int num_hits = 0, num_roofs = 0, num_walls = 0;
  double worst_ground = 0;
  for (int k = 0; k < 300; ++k) {
    const Eigen::Vector3d origin(xy(rng), xy(rng), 80);
    const double a = angle(rng), b = azimuth(rng);
    const Eigen::Vector3d dir(std::sin(a) * std::cos(b), std::sin(a) * std::sin(b), -std::cos(a));
    const auto hit = scene_->Cast(origin, dir);
    if (!hit) continue;  // left the extent
    ++num_hits;
    EXPECT_LT((origin + hit->t * dir - hit->point).norm(), 1e-6);
    const double x = hit->point.x(), y = hit->point.y();
    if (hit->kind == SurfaceKind::kGround) {
      // The bilinear height grid (0.5 m cells) approximates the smooth relief to millimetres.
      worst_ground = std::max(worst_ground, std::abs(hit->point.z() - terrain_->GroundHeight(x, y)));
      EXPECT_EQ(hit->building, -1);
    } else {
      ASSERT_GE(hit->building, 0);
      const Building& bld = terrain_->buildings.at(hit->building);
      EXPECT_GE(x, bld.min_xy.x() - 1e-6);
      EXPECT_LE(x, bld.max_xy.x() + 1e-6);
      EXPECT_GE(y, bld.min_xy.y() - 1e-6);
      EXPECT_LE(y, bld.max_xy.y() + 1e-6);
      if (hit->kind == SurfaceKind::kRoof) {
        ++num_roofs;
        EXPECT_DOUBLE_EQ(hit->point.z(), bld.top_z);
        EXPECT_EQ(hit->normal, Eigen::Vector3d::UnitZ());
      } else {
        ++num_walls;
        EXPECT_LE(hit->point.z(), bld.top_z + 1e-6);
        EXPECT_NEAR(hit->normal.z(), 0, 1e-12);
        EXPECT_LT(hit->normal.dot(dir), 0);  // the wall faces the ray
      }
    }
    // Before the hit the ray stays above the surface (sampled every 0.5 m).
    for (double t = 0; t < hit->t - 0.5; t += 0.5) {
      const Eigen::Vector3d p = origin + t * dir;
      ASSERT_GT(p.z(), terrain_->SurfaceHeight(p.x(), p.y()) - 0.05) << "ray " << k << " passed through at t " << t;
    }
  }
  EXPECT_GT(num_hits, 200);
  EXPECT_GT(num_roofs, 10);
  EXPECT_GT(num_walls, 0);
  EXPECT_LT(worst_ground, 0.01);
  // Rays going up, or leaving the extent before reaching the ground, miss.
  EXPECT_FALSE(scene_->Cast({64, 64, 80}, {0, 0, 1}).has_value());
  EXPECT_FALSE(scene_->Cast({64, 64, 80}, Eigen::Vector3d(1, 0, -0.01).normalized()).has_value());
}

TEST_F(SceneTest, MarkerIsBakedIntoTheTexture) {
  // A 2 m checker at (20.5, 20.5): bright where dx and dy have the same sign, dark otherwise.
  const double z = terrain_->GroundHeight(20.5, 20.5);
  const Eigen::Vector3d du(0.02, 0, 0), dv(0, 0.02, 0);  // a small footprint
  const Eigen::Vector3d bright = scene_->FilteredAlbedo({21.0, 21.0, z}, du, dv);
  const Eigen::Vector3d bright2 = scene_->FilteredAlbedo({20.0, 20.0, z}, du, dv);
  const Eigen::Vector3d dark = scene_->FilteredAlbedo({21.0, 20.0, z}, du, dv);
  const Eigen::Vector3d dark2 = scene_->FilteredAlbedo({20.0, 21.0, z}, du, dv);
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(bright[c], 0.96, 0.02) << c;
    EXPECT_NEAR(bright2[c], 0.96, 0.02) << c;
    EXPECT_NEAR(dark[c], 0.04, 0.02) << c;
    EXPECT_NEAR(dark2[c], 0.04, 0.02) << c;
  }
  // A footprint covering the whole marker averages its four squares.
  const Eigen::Vector3d mean = scene_->FilteredAlbedo({20.5, 20.5, z}, Eigen::Vector3d(2, 0, 0), Eigen::Vector3d(0, 2, 0));
  EXPECT_GT(mean.x(), 0.2);
  EXPECT_LT(mean.x(), 0.8);
  EXPECT_NEAR(scene_->texel_m(), 0.05, 1e-12);
}

}  // namespace
}  // namespace psfm::render_internal
