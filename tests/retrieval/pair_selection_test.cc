#include "retrieval/pair_selection.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <map>

#include <unistd.h>

#include "core/check.h"
#include "core/timer.h"
#include "features/sift.h"
#include "geometry/geodesy.h"
#include "retrieval/gps_pairs.h"
#include "synth/overlap.h"
#include "synth/survey.h"
#include "testing/retrieval_synthetic.h"

namespace psfm {
namespace {

double Recall(const ImagePairList& pairs, const std::set<std::pair<image_t, image_t>>& truth) {
  size_t found = 0;
  for (const auto& p : pairs) found += truth.count(p);
  return truth.empty() ? 1.0 : static_cast<double>(found) / truth.size();
}

// The acceptance of issue 3 on synthetic descriptors: an 8 x 6 grid of footprints (each image
// overlaps its 8 neighbours), tree trained on the dataset, top-K = 12 per image.
TEST(RetrievalPairs, RecallsOverlappingPairsOnSyntheticGrid) {
  const testing::RetrievalScene scene = testing::MakeRetrievalScene({});
  AutoTreeOptions auto_tree;
  auto_tree.tree.branching = 8;
  auto_tree.tree.depth = 4;
  auto_tree.min_descriptors_per_word = 4;
  const VocabTree tree = TrainTreeOnSample(scene.descriptors, auto_tree);
  RetrievalOptions options;
  options.min_score_ratio = 0;  // the paper's fixed top-K
  options.top_k = 12;
  options.num_features = 1500;
  Timer timer;
  const ImagePairList pairs = RetrievalPairs(tree, scene.image_ids, scene.descriptors, options);
  const double recall = Recall(pairs, scene.overlapping);
  RecordProperty("recall", std::to_string(recall));
  std::printf("grid 8x6: %zu overlapping pairs, %zu retrieved, recall %.3f, %zu words, %.2f s\n",
              scene.overlapping.size(), pairs.size(), recall, tree.NumWords(), timer.ElapsedSeconds());
  EXPECT_GE(recall, 0.9);
  for (const auto& p : pairs) EXPECT_LT(p.first, p.second);
  EXPECT_TRUE(std::is_sorted(pairs.begin(), pairs.end()));
  // Same pairs with another thread count.
  options.num_threads = 1;
  EXPECT_EQ(RetrievalPairs(tree, scene.image_ids, scene.descriptors, options), pairs);
}

// The acceptance of issue 3 on real pixels: a rendered nadir survey (48 images, 80% forward and
// 70% side overlap, terrain with relief and buildings), SIFT + RootSIFT on every image, a tree
// trained on the survey's own top-scale features, top-K = 15 per image. Pairs sharing at least
// 30% of their footprint (mean of both directions, occlusion-aware) must be retrieved.
// A 48-image rendered nadir survey: its top-scale descriptors and the truly overlapping pairs
// (>= 30% of the footprint shared, mean of both directions).
struct RenderedRetrievalCase {
  std::vector<image_t> ids;
  std::vector<Descriptors> top_scale;
  std::set<std::pair<image_t, image_t>> overlapping;
};

const RenderedRetrievalCase& RenderedCase() {
  static const RenderedRetrievalCase c = [] {
    RenderedRetrievalCase out;
    SurveyOptions survey_options;
    survey_options.num_images = 48;
    survey_options.flight.image_width = 800;
    survey_options.flight.image_height = 600;
    survey_options.flight.focal_px = 700;
    survey_options.seed = 5;
    Survey survey;
    std::unique_ptr<TerrainRenderer> renderer;
    PlanSurvey(survey_options, &survey, &renderer);
    const size_t n = survey.plan.images.size();
    SiftOptions sift;
    sift.max_num_features = 4000;
    out.top_scale.resize(n);
    for (size_t k = 0; k < n; ++k) {
      const RgbImage rgb = renderer->Render(survey.camera, survey.plan.images[k].cam_from_world, k);
      GrayImage gray{rgb.width, rgb.height, std::vector<uint8_t>(static_cast<size_t>(rgb.width) * rgb.height)};
      for (size_t p = 0; p < gray.pixels.size(); ++p)
        gray.pixels[p] = static_cast<uint8_t>(
            std::lround(0.299 * rgb.data[3 * p] + 0.587 * rgb.data[3 * p + 1] + 0.114 * rgb.data[3 * p + 2]));
      const SiftFeatures features = ExtractSift(gray, sift);
      out.top_scale[k] = SelectTopScaleFeatures(features.keypoints, features.descriptors, 1500);
      out.ids.push_back(static_cast<image_t>(k + 1));
    }
    for (const OverlapPair& p : OverlappingPairs(survey, *renderer, 0.3))
      out.overlapping.insert({out.ids[p.i], out.ids[p.j]});
    return out;
  }();
  return c;
}

TEST(RetrievalPairs, RecallsOverlappingPairsOnRenderedSurvey) {
  const RenderedRetrievalCase& c = RenderedCase();
  const std::vector<image_t>& ids = c.ids;
  const std::vector<Descriptors>& top_scale = c.top_scale;
  const std::set<std::pair<image_t, image_t>>& overlapping = c.overlapping;
  const size_t n = ids.size();
  ASSERT_GE(n, 40u);
  for (const Descriptors& d : top_scale) ASSERT_EQ(d.rows(), 1500);
  ASSERT_GT(overlapping.size(), 3 * n);  // every image overlaps several others

  const VocabTree tree = TrainTreeOnSample(top_scale, AutoTreeOptions());
  RetrievalOptions options;
  options.min_score_ratio = 0;  // the paper's fixed top-K
  options.top_k = 15;
  const ImagePairList pairs = RetrievalPairs(tree, ids, top_scale, options);
  const double recall = Recall(pairs, overlapping);
  RecordProperty("recall", std::to_string(recall));
  std::printf("rendered survey: %zu images, %zu overlapping pairs, %zu retrieved (K = %d), recall %.3f, %zu words\n",
              n, overlapping.size(), pairs.size(), options.top_k, recall, tree.NumWords());
  // Measured: recall 0.969 (a miss rate of 0.031; 0.91 allows 2.9x that), 415 pairs retrieved
  // (session 6, two orientations per location; 0.958 and 417 with one).
  EXPECT_GE(recall, 0.91);
  // Top-K retrieval: every image is in at least K pairs (its own K best), and there are at
  // most n K distinct pairs (each query adds at most K): 735 here, of 1,176 in all.
  std::map<image_t, size_t> pairs_of;
  for (const auto& p : pairs) {
    ++pairs_of[p.first];
    ++pairs_of[p.second];
  }
  ASSERT_EQ(pairs_of.size(), n);
  for (const auto& [id, count] : pairs_of) EXPECT_GE(count, static_cast<size_t>(options.top_k)) << id;
  EXPECT_LE(pairs.size(), n * options.top_k);
}

// The adaptive budget (issue 14 "Pairs") on the same survey: the paper's K = 100 asks for every
// pair of these 49 images; the score rule keeps what overlaps. The sweep over the ratio and the
// floor K is printed (the measurement behind the defaults); the default rule is asserted.
TEST(RetrievalPairs, AdaptiveBudgetOnRenderedSurvey) {
  const RenderedRetrievalCase& c = RenderedCase();
  const VocabTree tree = TrainTreeOnSample(c.top_scale, AutoTreeOptions());
  for (double ratio : {0.0, 0.1, 0.15, 0.2, 0.25, 0.3, 0.4}) {
    for (int min_k : {5, 10}) {
      RetrievalOptions options;
      options.min_score_ratio = ratio;
      options.min_top_k = min_k;
      const ImagePairList pairs = RetrievalPairs(tree, c.ids, c.top_scale, options);
      std::printf("adaptive: ratio %.2f, min K %d: %zu pairs, recall %.3f\n", ratio, min_k, pairs.size(),
                  Recall(pairs, c.overlapping));
    }
  }
  // The default (ratio 0.1, min K 10, at most K = 100). Measured: 419 of 1,176 pairs (the fixed
  // K = 15 takes 415 and recalls 0.969), recall 0.997 of the 289 overlapping pairs.
  const ImagePairList pairs = RetrievalPairs(tree, c.ids, c.top_scale, RetrievalOptions());
  EXPECT_GE(Recall(pairs, c.overlapping), 0.99);
  EXPECT_LE(pairs.size(), 600u);
  EXPECT_GE(pairs.size(), c.overlapping.size());
}

// Issue 13 item 3a: GPS neighbours recall >= 0.95 of the truly overlapping pairs (>= 30% of the
// footprint shared, as for retrieval above) of a rendered nadir survey whose GPS has sigma 3 m
// horizontally and 5 m vertically, with the default neighbour rule, at 80/70% and 85/80%
// forward/side overlap. The sweep over k and the radius ratio is the measurement behind the
// defaults. (Oblique rigs are out of GPS neighbours' reach: a 45-degree camera sees ground up to
// 2.5 flight heights ahead, so overlapping obliques are far apart; on the five-camera rig,
// 210 images, k = 20 recalled 0.12 and k = 50 with 1.5 x radius 0.56. There retrieval, which
// `psfm reconstruct` always runs, carries the recall.)
TEST(GpsNeighborPairs, RecallsOverlappingPairsOfNoisyGpsSurvey) {
  for (const double overlap : {0.8, 0.85}) {
    SurveyOptions survey_options;
    survey_options.num_images = 120;
    survey_options.flight.forward_overlap = overlap;
    survey_options.flight.side_overlap = overlap - 0.1 + (overlap > 0.8 ? 0.05 : 0.0);
    survey_options.flight.image_width = 800;
    survey_options.flight.image_height = 600;
    survey_options.flight.focal_px = 700;
    survey_options.gps_sigma_horizontal_m = 3.0;
    survey_options.gps_sigma_vertical_m = 5.0;
    survey_options.seed = 9;
    Survey survey;
    std::unique_ptr<TerrainRenderer> renderer;
    PlanSurvey(survey_options, &survey, &renderer);
    const size_t n = survey.plan.images.size();
    std::vector<image_t> ids;
    for (size_t k = 0; k < n; ++k) ids.push_back(static_cast<image_t>(k + 1));
    std::set<std::pair<image_t, image_t>> overlapping;
    for (const OverlapPair& p : OverlappingPairs(survey, *renderer, 0.3)) overlapping.insert({ids[p.i], ids[p.j]});
    ASSERT_GT(overlapping.size(), 3 * n);
    const std::vector<Eigen::Vector3d> enu = Wgs84ToEnuAtMean(survey.gps_lat_lon_alt);
    for (int k : {10, 15, 20, 30, 50}) {
      for (double ratio : {0.0, 1.0, 1.5}) {
        GpsPairOptions o;
        o.num_neighbors = k;
        o.radius_ratio = ratio;
        double radius = 0;
        const ImagePairList pairs = GpsNeighborPairs(ids, enu, o, &radius);
        std::printf("overlap %.2f/%.2f, %zu images, %zu overlapping: k %2d ratio %.1f radius %6.1f m: %5zu pairs, "
                    "recall %.3f\n", survey_options.flight.forward_overlap, survey_options.flight.side_overlap, n,
                    overlapping.size(), k, ratio, radius, pairs.size(), Recall(pairs, overlapping));
      }
    }
    const ImagePairList pairs = GpsNeighborPairs(ids, enu, GpsPairOptions());
    const double recall = Recall(pairs, overlapping);
    RecordProperty("recall_" + std::to_string(static_cast<int>(100 * overlap)), std::to_string(recall));
    EXPECT_GE(recall, 0.95) << overlap;
    EXPECT_LT(pairs.size(), n * (n - 1) / 4) << overlap;  // neighbours, not near-exhaustive
    GpsPairOptions one_thread;
    one_thread.num_threads = 1;
    EXPECT_EQ(GpsNeighborPairs(ids, enu, one_thread), pairs);
  }
}

// The database driver: features read from SQLite, top-scale selection, tree trained on the fly.
TEST(SelectRetrievalPairs, TrainsTreeOnDatabaseAndRecallsOverlaps) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("psfm_pair_selection_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const testing::RetrievalScene scene = testing::MakeRetrievalScene({});
  Database db((dir / "db.sqlite").string());
  const camera_t cam = db.WriteCamera(Camera::Pinhole(kInvalidCameraId, 1600, 1600, 1000, 1000, 800, 800));
  for (size_t i = 0; i < scene.image_ids.size(); ++i) {
    ImageRecord r;
    r.image_id = scene.image_ids[i];
    r.name = "img" + std::to_string(i) + ".jpg";
    r.camera_id = cam;
    ASSERT_EQ(db.WriteImage(r), scene.image_ids[i]);
    db.WriteKeypoints(r.image_id, scene.keypoints[i]);
    db.WriteDescriptors(r.image_id, scene.descriptors[i]);
  }
  RetrievalOptions options;
  options.min_score_ratio = 0;  // the paper's fixed top-K
  options.top_k = 12;
  AutoTreeOptions auto_tree;
  auto_tree.tree.branching = 8;
  auto_tree.min_descriptors_per_word = 4;
  const RetrievalReport report = SelectRetrievalPairs(db, nullptr, options, auto_tree);
  EXPECT_TRUE(report.trained_tree);
  EXPECT_EQ(report.num_images, scene.image_ids.size());
  EXPECT_GT(report.num_words, 100u);
  EXPECT_GE(Recall(report.pairs, scene.overlapping), 0.9);
  fs::remove_all(dir);
}

TEST(AdaptiveCut, HandMadeScores) {
  const std::vector<RetrievalResult> results = {{1, 1.0}, {2, 0.75}, {3, 0.625}, {4, 0.5}, {5, 0.375}, {6, 0.25}};
  RetrievalOptions options;
  EXPECT_EQ(AdaptiveCut(results, 0.25, options), 6u);  // ratio 0: fixed top-K
  options.min_score_ratio = 0.5;                       // cut = 0.25 + 0.5 * (1 - 0.25) = 0.625
  options.min_top_k = 1;
  EXPECT_EQ(AdaptiveCut(results, 0.25, options), 3u);
  options.min_top_k = 4;                               // the first 4 whatever their score
  EXPECT_EQ(AdaptiveCut(results, 0.25, options), 4u);
  options.min_top_k = 10;
  EXPECT_EQ(AdaptiveCut(results, 0.25, options), 6u);
  options.min_top_k = 1;
  EXPECT_EQ(AdaptiveCut(results, 0.0, options), 4u);   // floor 0: cut 0.5
  options.min_score_ratio = 1.0;                       // only results as good as the best
  EXPECT_EQ(AdaptiveCut(results, 0.25, options), 1u);
  EXPECT_EQ(AdaptiveCut({}, 0.0, options), 0u);
}

TEST(RetrievalPairs, TopKAtLeastNMinusOneGivesAllPairs) {
  testing::RetrievalSceneOptions so;
  so.grid_cols = 3;
  so.grid_rows = 2;
  so.points_per_footprint = 50;
  const testing::RetrievalScene scene = testing::MakeRetrievalScene(so);
  const VocabTree tree = TrainTreeOnSample(scene.descriptors, {});
  RetrievalOptions options;
  options.min_score_ratio = 0;  // the paper's fixed top-K
  options.top_k = 5;
  EXPECT_EQ(RetrievalPairs(tree, scene.image_ids, scene.descriptors, options).size(), 15u);
}

TEST(SelectTopScaleFeatures, KeepsLargestScalesInOrder) {
  std::vector<Keypoint> kps(5);
  const float scales[5] = {2, 9, 1, 9, 5};
  Descriptors d(5, 128);
  for (int i = 0; i < 5; ++i) {
    kps[i].scale = scales[i];
    d.row(i).setConstant(static_cast<uint8_t>(i));
  }
  const Descriptors top = SelectTopScaleFeatures(kps, d, 3);
  ASSERT_EQ(top.rows(), 3);
  EXPECT_EQ(top(0, 0), 1);  // scale 9, first
  EXPECT_EQ(top(1, 0), 3);  // scale 9, second
  EXPECT_EQ(top(2, 0), 4);  // scale 5
  EXPECT_EQ(SelectTopScaleFeatures(kps, d, 10).rows(), 5);
}

TEST(AutoTreeDepth, FollowsSampleSize) {
  AutoTreeOptions o;  // branching 10, max depth 5, 5 descriptors per word
  EXPECT_EQ(AutoTreeDepth(100, o), 1);
  EXPECT_EQ(AutoTreeDepth(4000, o), 2);
  EXPECT_EQ(AutoTreeDepth(60000, o), 4);
  EXPECT_EQ(AutoTreeDepth(100000000, o), 5);
}

TEST(ExhaustivePairs, AllPairsSorted) {
  const ImagePairList p = ExhaustivePairs({4, 2, 7});
  const ImagePairList expected = {{2, 4}, {2, 7}, {4, 7}};
  EXPECT_EQ(p, expected);
  EXPECT_TRUE(ExhaustivePairs({3}).empty());
}

TEST(SequentialPairs, WindowByNameOrder) {
  std::vector<ImageRecord> images(4);
  const char* names[4] = {"c.jpg", "a.jpg", "d.jpg", "b.jpg"};
  for (int i = 0; i < 4; ++i) {
    images[i].image_id = static_cast<image_t>(i + 1);
    images[i].name = names[i];
  }
  // order a(2) b(4) c(1) d(3); overlap 2: a-b a-c b-c b-d c-d
  const ImagePairList p = SequentialPairs(images, 2);
  const ImagePairList expected = {{1, 2}, {1, 3}, {1, 4}, {2, 4}, {3, 4}};
  EXPECT_EQ(p, expected);
  EXPECT_THROW(SequentialPairs(images, 0), InputError);
}

TEST(NormalizePairs, OrientsSortsDeduplicates) {
  ImagePairList p = {{3, 1}, {1, 3}, {2, 2}, {1, 2}};
  NormalizePairs(&p);
  const ImagePairList expected = {{1, 2}, {1, 3}};
  EXPECT_EQ(p, expected);
}

}  // namespace
}  // namespace psfm
