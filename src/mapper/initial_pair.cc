#include "mapper/initial_pair.h"

#include <algorithm>
#include <cmath>

#include "core/random.h"
#include "geometry/pixel_threshold.h"
#include "geometry/relative_pose.h"
#include "geometry/triangulation.h"
#include "mapper/spread_score.h"

namespace psfm {

std::vector<std::pair<image_t, image_t>> RankInitialPairs(const MapperState& s, const IncrementalMapperOptions& options,
                                                          const std::set<std::pair<image_t, image_t>>& tried) {
  const CorrespondenceGraph& g = *s.graph;
  struct Candidate {
    double score;
    image_t a, b;
  };
  std::vector<Candidate> candidates;
  for (image_t a : g.ImageIds()) {
    const size_t ia = g.ImageIndex(a);
    if (s.used[ia] || s.rec.images.at(a).registered) continue;
    for (const auto& [b, n] : g.Neighbors(a)) {
      if (b <= a || n < options.init_min_num_inliers) continue;
      if (s.used[g.ImageIndex(b)] || s.rec.images.at(b).registered || tried.count({a, b})) continue;
      candidates.push_back(Candidate{static_cast<double>(n), a, b});
    }
  }
  // Pre-rank by match count, then weight the best few by the spread of their matches.
  std::sort(candidates.begin(), candidates.end(), [](const Candidate& x, const Candidate& y) {
    return x.score != y.score ? x.score > y.score : std::make_pair(x.a, x.b) < std::make_pair(y.a, y.b);
  });
  const size_t keep = std::min(candidates.size(), static_cast<size_t>(4 * options.init_max_num_trials));
  candidates.resize(keep);
  for (Candidate& c : candidates) {
    std::vector<Eigen::Vector2d> pa, pb;
    for (const FeatureMatch& m : g.FindMatchesBetween(c.a, c.b)) {
      pa.push_back(s.rec.images.at(c.a).points2D[m.idx1].xy);
      pb.push_back(s.rec.images.at(c.b).points2D[m.idx2].xy);
    }
    const Camera& ca = s.rec.cameras.at(s.rec.images.at(c.a).camera_id);
    const Camera& cb = s.rec.cameras.at(s.rec.images.at(c.b).camera_id);
    c.score *= std::min(SpreadScore(ca, pa), SpreadScore(cb, pb));
  }
  std::sort(candidates.begin(), candidates.end(), [](const Candidate& x, const Candidate& y) {
    return x.score != y.score ? x.score > y.score : std::make_pair(x.a, x.b) < std::make_pair(y.a, y.b);
  });
  std::vector<std::pair<image_t, image_t>> out;
  for (const Candidate& c : candidates) {
    if (static_cast<int>(out.size()) >= options.init_max_num_trials) break;
    out.emplace_back(c.a, c.b);
  }
  return out;
}

bool TryInitialPair(image_t a, image_t b, const IncrementalMapperOptions& options, MapperState* s) {
  const std::vector<FeatureMatch> matches = s->graph->FindMatchesBetween(a, b);
  if (static_cast<int>(matches.size()) < options.init_min_num_inliers) return false;
  std::vector<Eigen::Vector3d> bearings1, bearings2;
  for (const FeatureMatch& m : matches) {
    bearings1.push_back(Normalized(*s, a, m.idx1).homogeneous().normalized());
    bearings2.push_back(Normalized(*s, b, m.idx2).homogeneous().normalized());
  }
  const Camera& ca = s->rec.cameras.at(s->rec.images.at(a).camera_id);
  const Camera& cb = s->rec.cameras.at(s->rec.images.at(b).camera_id);
  RansacOptions ransac;
  ransac.max_error = PixelsToNormalized(options.init_max_error_px, ca, cb);
  ransac.seed = DeriveSeed(options.seed, PairId(a, b));
  const RelativePoseReport rel = EstimateRelativePose(bearings1, bearings2, ransac);
  if (!rel.success || static_cast<int>(rel.num_inliers) < options.init_min_num_inliers) return false;

  // Two-view triangulation of the inliers with the first camera at the origin.
  const std::vector<Rigid3d> poses = {Rigid3d(), rel.cam2_from_cam1};
  TriangulationOptions tri;
  tri.min_angle_deg = options.filter_min_tri_angle_deg;
  std::vector<std::pair<FeatureMatch, Eigen::Vector3d>> points;
  std::vector<double> angles;
  const Eigen::Vector3d c1 = Eigen::Vector3d::Zero(), c2 = ProjectionCenter(rel.cam2_from_cam1);
  for (size_t k = 0; k < matches.size(); ++k) {
    if (!rel.inlier_mask[k]) continue;
    const auto xyz = TriangulatePoint(poses, {Normalized(*s, a, matches[k].idx1), Normalized(*s, b, matches[k].idx2)}, tri);
    if (!xyz) continue;
    points.emplace_back(matches[k], *xyz);
    angles.push_back(TriangulationAngleDeg(c1, c2, *xyz));
  }
  if (static_cast<int>(points.size()) < options.init_min_num_inliers / 2) return false;
  std::nth_element(angles.begin(), angles.begin() + angles.size() / 2, angles.end());
  if (angles[angles.size() / 2] < options.init_min_tri_angle_deg) return false;

  RegisterImagePose(s, a, poses[0]);
  RegisterImagePose(s, b, poses[1]);
  for (const auto& [m, xyz] : points) {
    // An outlier match can reuse a feature: the first match of a feature wins.
    if (s->rec.images.at(a).points2D[m.idx1].HasPoint3D() || s->rec.images.at(b).points2D[m.idx2].HasPoint3D()) continue;
    if (ReprojectionErrorPx(*s, a, m.idx1, xyz) > options.tri_max_error_px ||
        ReprojectionErrorPx(*s, b, m.idx2, xyz) > options.tri_max_error_px)
      continue;
    AddPointWithTrack(s, xyz, {TrackElement{a, m.idx1}, TrackElement{b, m.idx2}});
  }
  return true;
}

}  // namespace psfm
