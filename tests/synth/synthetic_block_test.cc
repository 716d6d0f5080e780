#include "synth/synthetic_block.h"

#include <cstdio>
#include <ctime>
#include <filesystem>
#include <set>

#include <unistd.h>

#include <gtest/gtest.h>

#include "core/check.h"
#include "core/timer.h"

namespace psfm {
namespace {

SyntheticBlockOptions SmallOptions() {
  SyntheticBlockOptions o;
  o.num_images = 40;
  o.points_per_image = 400;
  o.seed = 11;
  return o;
}

TEST(GenerateSyntheticBlock, DeterministicForSeed) {
  SyntheticBlockOptions o = SmallOptions();
  o.num_threads = 1;
  const SyntheticBlock a = GenerateSyntheticBlock(o);
  o.num_threads = 2;
  const SyntheticBlock b = GenerateSyntheticBlock(o);
  ASSERT_EQ(a.ground_truth.images.size(), b.ground_truth.images.size());
  ASSERT_EQ(a.ground_truth.points3D.size(), b.ground_truth.points3D.size());
  for (const auto& [id, im] : a.ground_truth.images) {
    const Image& other = b.ground_truth.images.at(id);
    ASSERT_EQ(im.points2D.size(), other.points2D.size());
    for (size_t k = 0; k < im.points2D.size(); ++k) {
      EXPECT_EQ(im.points2D[k].xy, other.points2D[k].xy);
      EXPECT_EQ(im.points2D[k].point3D_id, other.points2D[k].point3D_id);
    }
  }
  ASSERT_EQ(a.input.pairs.size(), b.input.pairs.size());
  for (size_t i = 0; i < a.input.pairs.size(); ++i) EXPECT_EQ(a.input.pairs[i].matches, b.input.pairs[i].matches);
  o.seed = 12;
  const SyntheticBlock c = GenerateSyntheticBlock(o);
  EXPECT_NE(c.ground_truth.images.begin()->second.points2D[0].xy, a.ground_truth.images.begin()->second.points2D[0].xy);
}

TEST(GenerateSyntheticBlock, ObservationsInsideImagesAndNoisy) {
  const SyntheticBlockOptions o = SmallOptions();
  const SyntheticBlock block = GenerateSyntheticBlock(o);
  const Reconstruction& gt = block.ground_truth;
  EXPECT_NEAR(block.gsd_m, 100.0 / 1400, 1e-12);
  EXPECT_EQ(gt.cameras.size(), 1u);
  EXPECT_TRUE(gt.cameras.at(1).HasDistortion());
  EXPECT_NEAR(static_cast<double>(gt.images.size()), o.num_images, 10);
  double sum2 = 0;
  size_t n = 0;
  for (const auto& [id, im] : gt.images) {
    const Camera& cam = gt.cameras.at(im.camera_id);
    EXPECT_TRUE(im.registered);
    EXPECT_EQ(block.input.images.at(id).keypoints.size(), im.points2D.size());
    for (size_t k = 0; k < im.points2D.size(); ++k) {
      const Point2D& p = im.points2D[k];
      EXPECT_EQ(block.input.images.at(id).keypoints[k], p.xy);
      EXPECT_TRUE(p.xy.x() >= 0 && p.xy.y() >= 0 && p.xy.x() <= cam.width - 1 && p.xy.y() <= cam.height - 1);
    }
    EXPECT_GT(im.NumPoints3D(), 150u) << im.name;
    EXPECT_LT(im.NumPoints3D(), 480u) << im.name;
  }
  for (const auto& [pid, pt] : gt.points3D) {
    EXPECT_GE(pt.track.size(), 2u);
    for (const auto& el : pt.track) {
      const double e = ReprojectionError(gt, pt, el);
      sum2 += e * e;
      ++n;
      EXPECT_LT(e, 6 * o.noise_px);
    }
  }
  // Reprojection error is 2D Gaussian noise: E[e^2] = 2 sigma^2.
  EXPECT_NEAR(std::sqrt(sum2 / n / 2), o.noise_px, 0.03);
  EXPECT_GT(MeanTrackLength(gt), 4);
}

TEST(GenerateSyntheticBlock, PointsOnRoofsWallsAndGround) {
  const SyntheticBlock block = GenerateSyntheticBlock(SmallOptions());
  int kinds[3] = {0, 0, 0};
  for (const auto& [pid, pt] : block.ground_truth.points3D) ++kinds[static_cast<int>(block.terrain.KindAt(pt.xyz))];
  EXPECT_GT(kinds[static_cast<int>(SurfaceKind::kGround)], 500);
  EXPECT_GT(kinds[static_cast<int>(SurfaceKind::kRoof)], 200);
  EXPECT_GT(kinds[static_cast<int>(SurfaceKind::kWall)], 20);
}

TEST(GenerateSyntheticBlock, OutlierRatioHonoured) {
  SyntheticBlockOptions o = SmallOptions();
  o.outlier_ratio = 0.3;
  const SyntheticBlock block = GenerateSyntheticBlock(o);
  const Reconstruction& gt = block.ground_truth;
  size_t wrong = 0, total = 0;
  for (const MapperPair& pair : block.input.pairs) {
    ASSERT_LT(pair.image_id1, pair.image_id2);
    std::set<point2D_t> seen1, seen2;
    size_t pair_true = 0;
    for (const FeatureMatch& m : pair.matches) {
      EXPECT_TRUE(seen1.insert(m.idx1).second);  // one-to-one
      EXPECT_TRUE(seen2.insert(m.idx2).second);
      const Point2D& p1 = gt.images.at(pair.image_id1).points2D.at(m.idx1);
      const Point2D& p2 = gt.images.at(pair.image_id2).points2D.at(m.idx2);
      const bool ok = p1.HasPoint3D() && p1.point3D_id == p2.point3D_id;
      wrong += !ok;
      pair_true += ok;
    }
    EXPECT_GE(pair_true, static_cast<size_t>(o.min_pair_matches));
    total += pair.matches.size();
  }
  EXPECT_EQ(wrong, block.stats.num_outlier_matches);
  EXPECT_EQ(total, block.stats.num_outlier_matches + block.stats.num_true_matches);
  EXPECT_NEAR(static_cast<double>(wrong) / total, 0.3, 0.01);
  EXPECT_GT(block.input.pairs.size(), 2 * gt.images.size());
}

TEST(GenerateSyntheticBlock, ObliqueRigSeesWalls) {
  SyntheticBlockOptions o = SmallOptions();
  o.rig = RigType::kOblique5;
  o.num_images = 50;
  const SyntheticBlock block = GenerateSyntheticBlock(o);
  EXPECT_EQ(block.ground_truth.cameras.size(), 5u);
  EXPECT_EQ(block.ground_truth.images.size() % 5, 0u);
  size_t wall_obs = 0;
  for (const auto& [pid, pt] : block.ground_truth.points3D)
    if (block.terrain.KindAt(pt.xyz) == SurfaceKind::kWall) wall_obs += pt.track.size();
  EXPECT_GT(wall_obs, 500u);
  // Oblique and nadir images are connected by matches.
  size_t cross = 0;
  for (const auto& pair : block.input.pairs)
    cross += block.ground_truth.images.at(pair.image_id1).camera_id != block.ground_truth.images.at(pair.image_id2).camera_id;
  EXPECT_GT(cross, 20u);
}

// Measured 2.0 s CPU (16 s wall on the loaded 2-core machine); asserted within 3x.
constexpr double kMaxCpuSeconds = 6;

TEST(GenerateSyntheticBlock, ThousandImageObliqueBlock) {
  SyntheticBlockOptions o;
  o.rig = RigType::kOblique5;
  o.num_images = 1000;
  o.points_per_image = 300;  // full density timing is reported by the CLI (psfm synth-block)
  const std::clock_t cpu_start = std::clock();
  const Timer wall;
  const SyntheticBlock block = GenerateSyntheticBlock(o);
  const double wall_s = wall.ElapsedSeconds();
  const double cpu_s = static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC;
  EXPECT_NEAR(static_cast<double>(block.stats.num_images), 1000, 100);
  EXPECT_GT(block.stats.num_points3D, 10000u);
  // The reported time is the generator's own wall time (inside the bracket), and the work
  // is bounded in CPU seconds, which a loaded machine does not inflate as it does wall time.
  EXPECT_GT(block.stats.seconds, 0.0);
  EXPECT_LE(block.stats.seconds, wall_s);
  std::printf("1000-image oblique block (300 points/image): %.2f s CPU, %.2f s wall\n", cpu_s, wall_s);
  EXPECT_LT(cpu_s, kMaxCpuSeconds);
  std::cout << "1000-image oblique block: " << block.stats.num_images << " images, " << block.stats.num_points3D
            << " points, " << block.stats.num_pairs << " pairs, " << block.stats.seconds << " s\n";
}

TEST(WriteSyntheticBlockToDatabase, RoundTripsThroughDatabase) {
  SyntheticBlockOptions o = SmallOptions();
  o.num_images = 20;
  const SyntheticBlock block = GenerateSyntheticBlock(o);
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("psfm_synth_db_test_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  {
    Database db((dir / "database.db").string());
    WriteSyntheticBlockToDatabase(block, &db);
  }
  Database db((dir / "database.db").string(), true);
  EXPECT_EQ(db.NumImages(), block.ground_truth.images.size());
  for (const auto& [id, im] : block.ground_truth.images) {
    const auto kps = db.ReadKeypoints(id);
    ASSERT_EQ(kps.size(), im.points2D.size());
    EXPECT_FLOAT_EQ(kps[0].x, static_cast<float>(im.points2D[0].xy.x()));
    EXPECT_EQ(db.ReadDescriptors(id).rows(), static_cast<Eigen::Index>(im.points2D.size()));
  }
  const MapperPair& pair = block.input.pairs.front();
  EXPECT_EQ(db.ReadMatches(pair.image_id1, pair.image_id2), pair.matches);
  const auto geom = db.ReadTwoViewGeometry(pair.image_id1, pair.image_id2);
  ASSERT_TRUE(geom.has_value());
  EXPECT_EQ(geom->config, TwoViewConfig::kCalibrated);
  EXPECT_EQ(geom->inliers, pair.matches);
  std::filesystem::remove_all(dir);
}

TEST(SyntheticBlockOptions, CheckNamesField) {
  SyntheticBlockOptions o;
  o.outlier_ratio = 0.95;
  try {
    o.Check();
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("outlier_ratio"), std::string::npos);
  }
  o = SyntheticBlockOptions();
  o.flight_height_m = 10;
  EXPECT_THROW(GenerateSyntheticBlock(o), InputError);
}

}  // namespace
}  // namespace psfm
