#include "mapper/triangulator.h"

#include <algorithm>
#include <cstdio>
#include <set>

#include <gtest/gtest.h>

#include "testing/scene_synthetic.h"

namespace psfm {
namespace {

struct Fixture {
  testing::MapperScene scene;
  CorrespondenceGraph graph;
  MapperState state;
  // Registers every image at its true pose, or only `registered` if given.
  explicit Fixture(double outlier_ratio, const std::vector<image_t>& registered = {})
      : scene(MakeScene(outlier_ratio)), graph(scene.input), state(MakeState()) {
    for (const auto& [id, image] : scene.truth.images)
      if (registered.empty() || std::count(registered.begin(), registered.end(), id))
        RegisterImagePose(&state, id, image.cam_from_world);
  }
  static testing::MapperScene MakeScene(double outlier_ratio) {
    testing::MapperSceneOptions o;
    o.num_points = 500;
    o.outlier_ratio = outlier_ratio;
    return testing::MakeMapperScene(o);
  }
  MapperState MakeState() {
    return MakeMapperState(scene.input, graph, {}, ComputeNormalizedFeatures(scene.input, graph, 1));
  }
  // Triangulates every track, then deletes the point of the lowest id with 6 or more
  // observations and returns it (an empty track when there is none).
  Point3D RemoveALongTrack() {
    RetriangulateAll({}, &state);
    point3D_t pid = kInvalidPoint3DId;
    for (const auto& [id, p] : state.rec.points3D)
      if (p.track.size() >= 6 && (pid == kInvalidPoint3DId || id < pid)) pid = id;
    if (pid == kInvalidPoint3DId) return Point3D();
    const Point3D original = state.rec.points3D.at(pid);
    DeletePoint(&state, pid);
    return original;
  }
  // Distance of every model point to the true point of its first observation, metres.
  double MaxPointError() const {
    double worst = 0;
    for (const auto& [id, p] : state.rec.points3D) {
      const TrackElement& el = p.track[0];
      const point3D_t truth = scene.truth.images.at(el.image_id).points2D[el.point2D_idx].point3D_id;
      worst = std::max(worst, (scene.truth.points3D.at(truth).xyz - p.xyz).norm());
    }
    return worst;
  }
};

TEST(TriangulateImage, CreatesThenContinuesPoints) {
  Fixture f(0);
  const TriangulationReport r1 = TriangulateImage(1, {}, &f.state);
  EXPECT_GE(r1.num_created, 0.95 * f.graph.NumObservations(1));  // every matched feature of the corner image
  EXPECT_EQ(r1.num_continued, 0u);
  EXPECT_LT(f.MaxPointError(), 1.0);
  // With every image registered, image 1's new points already hold its matches in image 2.
  const size_t before = f.state.rec.points3D.size();
  const TriangulationReport r2 = TriangulateImage(2, {}, &f.state);
  EXPECT_EQ(f.state.rec.points3D.size(), before + r2.num_created);
  // Counters: image 5 sees the points of images 1 and 2 through its matches.
  EXPECT_GT(f.state.num_visible[f.graph.ImageIndex(5)], 100);
}

// Image 2 registered after image 1 was triangulated: its features matched to image 1's points
// join them (continuation) instead of creating new points.
TEST(TriangulateImage, LaterImageContinuesExistingPoints) {
  Fixture f(0, {1, 3, 5});
  const TriangulationReport r1 = TriangulateImage(1, {}, &f.state);
  ASSERT_GT(r1.num_created, 100u);
  std::set<point3D_t> old_ids;
  for (const auto& kv : f.state.rec.points3D) old_ids.insert(kv.first);
  RegisterImagePose(&f.state, 2, f.scene.truth.images.at(2).cam_from_world);
  const TriangulationReport r2 = TriangulateImage(2, {}, &f.state);
  // Counted independently: old points that now hold image 2 are the continued ones.
  size_t continued = 0, new_with_image1 = 0;
  for (const auto& [id, p] : f.state.rec.points3D) {
    bool has1 = false, has2 = false;
    for (const TrackElement& el : p.track) {
      has1 |= el.image_id == 1;
      has2 |= el.image_id == 2;
    }
    if (old_ids.count(id)) continued += has2;
    else new_with_image1 += has1;
  }
  EXPECT_EQ(r2.num_continued, continued);
  EXPECT_EQ(f.state.rec.points3D.size(), old_ids.size() + r2.num_created);
  // Nearly every image-2 feature matched to image 1 continued one of its points.
  const int matches12 = f.graph.NumCorrespondencesBetween(1, 2);
  ASSERT_GT(matches12, 50);
  std::printf("continued %zu of %d matches with image 1, created %zu\n", r2.num_continued, matches12, r2.num_created);
  EXPECT_GE(r2.num_continued, 0.9 * matches12);
  // The rest of those matches (image-1 features left without a point by the first pass,
  // when image 2 was not registered) form new points with image 2: no match is lost.
  EXPECT_EQ(continued + new_with_image1, static_cast<size_t>(matches12));
}

TEST(TriangulateImage, RejectsOutlierMatches) {
  Fixture f(0.15);
  RetriangulateAll({}, &f.state);
  size_t wrong = 0, total = 0;
  for (const auto& [id, p] : f.state.rec.points3D) {
    std::map<point3D_t, int> votes;
    for (const TrackElement& el : p.track) ++votes[f.scene.truth.images.at(el.image_id).points2D[el.point2D_idx].point3D_id];
    int best = 0;
    for (const auto& kv : votes) best = std::max(best, kv.second);
    wrong += p.track.size() - best;
    total += p.track.size();
  }
  EXPECT_GT(total, 2000u);
  EXPECT_LT(static_cast<double>(wrong) / total, 0.01);
}

// The shared two-view rule (also parallel/register_remaining): a true pair gives the true
// point (within the keypoint noise); a view moved by 12 px across its epipolar line fails the 4 px reprojection test.
TEST(TriangulatePair, TruePairFitsAndMovedViewFails) {
  const testing::MapperScene scene = Fixture::MakeScene(0);
  const Point3D* point = nullptr;
  point3D_t first_id = 0;
  for (const auto& [id, p] : scene.truth.points3D)
    if (p.track.size() >= 3 && (!point || id < first_id)) {
      point = &p;
      first_id = id;
    }
  ASSERT_NE(point, nullptr);
  auto view = [&](const TrackElement& el, const Eigen::Vector2d& shift) {
    const Image& image = scene.truth.images.at(el.image_id);
    const Camera& camera = scene.truth.cameras.at(image.camera_id);
    const Eigen::Vector2d xy = image.points2D[el.point2D_idx].xy + shift;
    return TriangulationView{image.cam_from_world, &camera, xy, ImageToNormalized(camera, xy)};
  };
  const IncrementalMapperOptions options;
  const TrackElement ea = point->track.front(), eb = point->track.back();
  const TriangulationView a = view(ea, Eigen::Vector2d::Zero());
  const TriangulationView b = view(eb, Eigen::Vector2d::Zero());
  const std::optional<Eigen::Vector3d> xyz = TriangulatePair(a, b, options);
  ASSERT_TRUE(xyz.has_value());
  EXPECT_LT((*xyz - point->xyz).norm(), 0.6);  // noisy keypoints: 0.2 m measured
  EXPECT_TRUE(ViewFits(a, *xyz, options));
  // Epipolar direction in b: the projections of two points on a's ray through the point.
  const Eigen::Vector3d center_a = ProjectionCenter(a.cam_from_world);
  const Eigen::Vector3d farther = point->xyz + 10.0 * (point->xyz - center_a).normalized();
  Eigen::Vector2d p0, p1;
  ASSERT_TRUE(ProjectToImage(*b.camera, b.cam_from_world * point->xyz, &p0));
  ASSERT_TRUE(ProjectToImage(*b.camera, b.cam_from_world * farther, &p1));
  const Eigen::Vector2d along = (p1 - p0).normalized();
  const Eigen::Vector2d across(-along.y(), along.x());
  EXPECT_FALSE(TriangulatePair(a, view(eb, 12.0 * across), options).has_value());
}

TEST(CompleteAndMergeTracks, MergesSplitPoints) {
  Fixture f(0);
  // Split one long track into two points, then let the merger join them again.
  const Point3D original = f.RemoveALongTrack();
  ASSERT_GE(original.track.size(), 6u);
  const std::vector<TrackElement> a(original.track.begin(), original.track.begin() + 3);
  const std::vector<TrackElement> b(original.track.begin() + 3, original.track.end());
  const point3D_t pa = AddPointWithTrack(&f.state, original.xyz, a);
  AddPointWithTrack(&f.state, original.xyz, b);
  const TriangulationReport r = CompleteAndMergeTracks({pa}, {}, &f.state);
  EXPECT_EQ(r.num_merged, 1u);
  EXPECT_EQ(f.state.rec.points3D.at(pa).track.size(), original.track.size());
}

// A two-view twin with a poor depth drags the track-weighted mean off the long track's rays;
// the merge then takes the long track's point, which fits every observation.
TEST(CompleteAndMergeTracks, MergesATwoViewTwinWithAPoorDepth) {
  Fixture f(0);
  const Point3D original = f.RemoveALongTrack();
  ASSERT_GE(original.track.size(), 6u);
  const std::vector<TrackElement> a(original.track.begin(), original.track.end() - 2);
  const std::vector<TrackElement> b(original.track.end() - 2, original.track.end());
  // b's point lies on the ray of its first view, 40% deeper: it fits that view exactly.
  const Image& first = f.state.rec.images.at(b[0].image_id);
  const Eigen::Vector3d centre = first.cam_from_world.Inverse().translation;
  const Eigen::Vector3d deeper = original.xyz + 0.4 * (original.xyz - centre);
  const double na = a.size(), nb = b.size();
  const Eigen::Vector3d mean = (na * original.xyz + nb * deeper) / (na + nb);
  double worst_mean_error = 0;
  for (const TrackElement& el : original.track)
    worst_mean_error = std::max(worst_mean_error, ReprojectionErrorPx(f.state, el.image_id, el.point2D_idx, mean));
  ASSERT_GT(worst_mean_error, IncrementalMapperOptions().tri_max_error_px);  // the mean alone would not merge
  const point3D_t pa = AddPointWithTrack(&f.state, original.xyz, a);
  AddPointWithTrack(&f.state, deeper, b);
  const TriangulationReport r = CompleteAndMergeTracks({pa}, {}, &f.state);
  EXPECT_EQ(r.num_merged, 1u);
  ASSERT_TRUE(f.state.rec.points3D.count(pa));
  EXPECT_EQ(f.state.rec.points3D.at(pa).track.size(), original.track.size());
  EXPECT_EQ(f.state.rec.points3D.at(pa).xyz, original.xyz);
}

// Split points whose positions (both moved across the rays) fit no observation of the track
// stay apart: neither the mean nor either point is accepted.
TEST(CompleteAndMergeTracks, KeepsPointsApartWhenNoCandidateFits) {
  Fixture f(0);
  const Point3D original = f.RemoveALongTrack();
  ASSERT_GE(original.track.size(), 6u);
  const std::vector<TrackElement> a(original.track.begin(), original.track.begin() + 3);
  const std::vector<TrackElement> b(original.track.begin() + 3, original.track.end());
  const Eigen::Vector3d offset(3.0, -2.0, 1.0);  // metres
  const point3D_t pa = AddPointWithTrack(&f.state, original.xyz + offset, a);
  const point3D_t pb = AddPointWithTrack(&f.state, original.xyz + 1.1 * offset, b);
  const TriangulationReport r = CompleteAndMergeTracks({pa}, {}, &f.state);
  EXPECT_EQ(r.num_merged, 0u);
  EXPECT_EQ(f.state.rec.points3D.at(pa).track.size(), a.size());
  EXPECT_EQ(f.state.rec.points3D.at(pb).track.size(), b.size());
}

}  // namespace
}  // namespace psfm
