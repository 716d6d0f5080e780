#include "synth/synthetic_block.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <unordered_map>

#include <Eigen/Geometry>

#include "core/check.h"
#include "core/random.h"
#include "core/thread_pool.h"
#include "core/timer.h"

namespace psfm {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kIndexCellM = 10;        // cell of the point index used for frustum queries
constexpr double kMaxReachFactor = 3.0;   // footprints are clipped at this multiple of the height
constexpr double kOcclusionTolM = 0.05;   // a ray hit this close before the point still sees it
constexpr double kWallOffsetM = 0.01;     // wall points sit this far outside their face

double Uniform01(Rng* rng) { return static_cast<double>((*rng)() >> 11) * (1.0 / 9007199254740992.0); }

double Gaussian(Rng* rng) {
  const double u1 = (static_cast<double>((*rng)() >> 11) + 0.5) * (1.0 / 9007199254740992.0);
  const double u2 = Uniform01(rng);
  return std::sqrt(-2 * std::log(u1)) * std::cos(2 * kPi * u2);
}

// Draws floor(x) or ceil(x) with the right expectation.
int RandomRound(double x, Rng* rng) {
  const double f = std::floor(x);
  return static_cast<int>(f) + (Uniform01(rng) < x - f ? 1 : 0);
}

struct SurfacePoint {
  Eigen::Vector3d xyz;
  Eigen::Vector3d normal;  // outward surface normal (for back-face culling)
};

struct Box2d {
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(1e300), hi = Eigen::Vector2d::Constant(-1e300);
  void Extend(const Eigen::Vector2d& p) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
};

std::map<camera_t, Camera> MakeCameras(const SyntheticBlockOptions& o) {
  std::map<camera_t, Camera> cameras;
  const int slots = NumRigSlots(o.rig);
  for (int s = 0; s < slots; ++s) {
    const double f = o.focal_px * (1 + 0.002 * s);
    Camera c = Camera::Pinhole(static_cast<camera_t>(s + 1), o.image_width, o.image_height, f, f,
                               0.5 * o.image_width + 3.5 - s, 0.5 * o.image_height - 2.5 + 0.5 * s);
    if (o.distortion) {
      c.params[kK1] = -0.05 + 0.005 * s;
      c.params[kK2] = 0.02;
      c.params[kP1] = 1e-4;
      c.params[kP2] = -5e-5;
    }
    cameras[c.camera_id] = c;
  }
  return cameras;
}

// Bounding box on the ground of what a camera can see: its border rays (undistorted) clipped to
// the slab of terrain heights and to kMaxReachFactor * height horizontally.
Box2d ImageFootprint(const Camera& cam, const Rigid3d& cam_from_world, double z_lo, double z_hi) {
  const Rigid3d world_from_cam = cam_from_world.Inverse();
  const Eigen::Vector3d c = ProjectionCenter(cam_from_world);
  const double reach = kMaxReachFactor * std::max(1.0, c.z() - z_lo);
  Box2d box;
  box.Extend(c.head<2>());
  const double w = cam.width - 1, h = cam.height - 1;
  for (int i = 0; i <= 8; ++i) {
    const double s = i / 8.0;
    for (const Eigen::Vector2d& px : {Eigen::Vector2d(s * w, 0), Eigen::Vector2d(s * w, h), Eigen::Vector2d(0, s * h),
                                     Eigen::Vector2d(w, s * h)}) {
      const Eigen::Vector3d d = world_from_cam.rotation * ImageToBearing(cam, px);
      for (double z : {z_lo, z_hi}) {
        double t = d.z() < -1e-9 ? (z - c.z()) / d.z() : 1e300;
        const double horiz = std::hypot(d.x(), d.y());
        if (horiz > 0) t = std::min(t, reach / horiz);
        if (t > 0 && t < 1e299) box.Extend((c + t * d).head<2>());
      }
    }
  }
  box.lo.array() -= 2.0;
  box.hi.array() += 2.0;
  return box;
}

// Samples points with `density` per m^2 on the ground, roofs and walls inside `area`.
std::vector<SurfacePoint> SampleSurface(const Terrain& terrain, const Box2d& area, double density, Rng* rng) {
  std::vector<SurfacePoint> pts;
  const Eigen::Vector2d size = area.hi - area.lo;
  const int n_ground = RandomRound(density * size.prod(), rng);
  for (int i = 0; i < n_ground; ++i) {
    const double x = area.lo.x() + size.x() * Uniform01(rng), y = area.lo.y() + size.y() * Uniform01(rng);
    if (terrain.BuildingAt(x, y, 0.05) >= 0) continue;
    pts.push_back({Eigen::Vector3d(x, y, terrain.GroundHeight(x, y)), Eigen::Vector3d::UnitZ()});
  }
  for (const Building& b : terrain.buildings) {
    const Eigen::Vector2d fp = b.max_xy - b.min_xy;
    const int n_roof = RandomRound(density * fp.prod(), rng);
    for (int i = 0; i < n_roof; ++i) {
      const Eigen::Vector3d p(b.min_xy.x() + fp.x() * Uniform01(rng), b.min_xy.y() + fp.y() * Uniform01(rng), b.top_z);
      pts.push_back({p, Eigen::Vector3d::UnitZ()});
    }
    for (int face = 0; face < 4; ++face) {  // -x, +x, -y, +y
      const bool along_y = face < 2;
      const double len = along_y ? fp.y() : fp.x();
      const double ground = terrain.GroundHeight(0.5 * (b.min_xy.x() + b.max_xy.x()), 0.5 * (b.min_xy.y() + b.max_xy.y()));
      const int n_wall = RandomRound(density * len * std::max(0.0, b.top_z - ground), rng);
      Eigen::Vector3d normal = Eigen::Vector3d::Zero();
      normal[along_y ? 0 : 1] = (face % 2 == 0) ? -1 : 1;
      for (int i = 0; i < n_wall; ++i) {
        const double u = Uniform01(rng);
        Eigen::Vector3d p;
        if (along_y) {
          p.x() = (face == 0 ? b.min_xy.x() : b.max_xy.x()) + normal.x() * kWallOffsetM;
          p.y() = b.min_xy.y() + u * fp.y();
        } else {
          p.x() = b.min_xy.x() + u * fp.x();
          p.y() = (face == 2 ? b.min_xy.y() : b.max_xy.y()) + normal.y() * kWallOffsetM;
        }
        const double g = terrain.GroundHeight(p.x(), p.y());
        if (g >= b.top_z - 0.1) continue;
        p.z() = g + 0.05 + (b.top_z - g - 0.1) * Uniform01(rng);
        pts.push_back({p, normal});
      }
    }
  }
  return pts;
}

// Uniform grid over the points' xy, cells of kIndexCellM, CSR layout.
struct PointIndex {
  Eigen::Vector2d origin;
  int nx = 0, ny = 0;
  std::vector<uint32_t> start, ids;
  PointIndex(const std::vector<SurfacePoint>& pts, const Box2d& area) : origin(area.lo) {
    nx = std::max(1, static_cast<int>(std::ceil((area.hi.x() - area.lo.x()) / kIndexCellM)));
    ny = std::max(1, static_cast<int>(std::ceil((area.hi.y() - area.lo.y()) / kIndexCellM)));
    std::vector<uint32_t> cell(pts.size());
    start.assign(static_cast<size_t>(nx) * ny + 1, 0);
    for (size_t i = 0; i < pts.size(); ++i) {
      cell[i] = CellOf(pts[i].xyz.x(), pts[i].xyz.y());
      ++start[cell[i] + 1];
    }
    std::partial_sum(start.begin(), start.end(), start.begin());
    ids.resize(pts.size());
    std::vector<uint32_t> fill(start.begin(), start.end() - 1);
    for (size_t i = 0; i < pts.size(); ++i) ids[fill[cell[i]]++] = static_cast<uint32_t>(i);
  }
  int Clamp(double v, double o, int n) const {
    return std::clamp(static_cast<int>(std::floor((v - o) / kIndexCellM)), 0, n - 1);
  }
  uint32_t CellOf(double x, double y) const {
    return static_cast<uint32_t>(Clamp(y, origin.y(), ny) * nx + Clamp(x, origin.x(), nx));
  }
};

struct Observation {
  uint32_t point = 0;
  Eigen::Vector2d xy;  // noisy pixel
};

// Visible, noisy observations of one image: in-frustum front-facing candidates, tested for
// occlusion in random order until points_per_image are visible.
std::vector<Observation> ObserveImage(const SyntheticBlockOptions& o, const Terrain& terrain, const Camera& cam,
                                      const Rigid3d& cam_from_world, const std::vector<SurfacePoint>& pts,
                                      const PointIndex& index, Rng* rng) {
  const Box2d fp = ImageFootprint(cam, cam_from_world, terrain.min_ground_z, std::max(terrain.max_top_z, terrain.max_ground_z));
  const Eigen::Vector3d center = ProjectionCenter(cam_from_world);
  const double max_nx = 1.3 * cam.width / (2 * cam.fx()), max_ny = 1.3 * cam.height / (2 * cam.fy());
  std::vector<Observation> obs;
  const int x0 = index.Clamp(fp.lo.x(), index.origin.x(), index.nx), x1 = index.Clamp(fp.hi.x(), index.origin.x(), index.nx);
  const int y0 = index.Clamp(fp.lo.y(), index.origin.y(), index.ny), y1 = index.Clamp(fp.hi.y(), index.origin.y(), index.ny);
  for (int cy = y0; cy <= y1; ++cy) {
    for (int cx = x0; cx <= x1; ++cx) {
      const size_t cell = static_cast<size_t>(cy) * index.nx + cx;
      for (uint32_t k = index.start[cell]; k < index.start[cell + 1]; ++k) {
        const uint32_t id = index.ids[k];
        const SurfacePoint& sp = pts[id];
        const Eigen::Vector3d pc = cam_from_world * sp.xyz;
        if (pc.z() <= 0.5 || std::abs(pc.x() / pc.z()) > max_nx || std::abs(pc.y() / pc.z()) > max_ny) continue;
        Eigen::Vector2d uv;
        if (!ProjectToImage(cam, pc, &uv)) continue;
        if (uv.x() < 0 || uv.y() < 0 || uv.x() > cam.width - 1 || uv.y() > cam.height - 1) continue;
        if (sp.normal.dot(sp.xyz - center) >= 0) continue;  // back face
        obs.push_back({id, uv});
      }
    }
  }
  // Occlusion tests in random order until points_per_image visible points are found (the
  // thinning of dense oblique views happens before the expensive ray casts).
  for (size_t k = obs.size(); k > 1; --k) std::swap(obs[k - 1], obs[(*rng)() % k]);
  std::vector<Observation> kept;
  kept.reserve(std::min(obs.size(), static_cast<size_t>(o.points_per_image)));
  for (const Observation& ob : obs) {
    if (kept.size() >= static_cast<size_t>(o.points_per_image)) break;
    const Eigen::Vector3d ray = pts[ob.point].xyz - center;
    const auto hit = terrain.IntersectRay(center, ray);
    if (!hit || (*hit - center).norm() < ray.norm() - kOcclusionTolM) continue;
    const Eigen::Vector2d noisy = ob.xy + o.noise_px * Eigen::Vector2d(Gaussian(rng), Gaussian(rng));
    if (noisy.x() < 0 || noisy.y() < 0 || noisy.x() > cam.width - 1 || noisy.y() > cam.height - 1) continue;
    kept.push_back({ob.point, noisy});
  }
  // Back to index order so that keypoint shuffling alone decides the keypoint order.
  std::sort(kept.begin(), kept.end(), [](const Observation& a, const Observation& b) { return a.point < b.point; });
  return kept;
}

Terrain MakeBlockTerrain(const SyntheticBlockOptions& o, const Box2d& area) {
  TerrainOptions to = o.terrain;
  if (to.max_x_m <= to.min_x_m || to.max_y_m <= to.min_y_m) {
    to.min_x_m = area.lo.x();
    to.min_y_m = area.lo.y();
    to.max_x_m = area.hi.x();
    to.max_y_m = area.hi.y();
  }
  return MakeTerrain(to);
}

}  // namespace

void SyntheticBlockOptions::Check() const {
  if (num_images < 2) throw InputError("SyntheticBlockOptions.num_images must be >= 2");
  if (points_per_image < 10) throw InputError("SyntheticBlockOptions.points_per_image must be >= 10");
  if (!(noise_px >= 0 && noise_px < 50)) throw InputError("SyntheticBlockOptions.noise_px must be in [0, 50)");
  if (!(outlier_ratio >= 0 && outlier_ratio < 0.9))
    throw InputError("SyntheticBlockOptions.outlier_ratio must be in [0, 0.9)");
  if (min_pair_matches < 1) throw InputError("SyntheticBlockOptions.min_pair_matches must be >= 1");
  if (!(distractor_ratio >= 0 && distractor_ratio <= 10))
    throw InputError("SyntheticBlockOptions.distractor_ratio must be in [0, 10]");
  if (!(flight_height_m > terrain.max_building_height_m + terrain.relief_m))
    throw InputError("SyntheticBlockOptions.flight_height_m must exceed terrain.max_building_height_m + relief_m");
  terrain.Check();
}

namespace {

FlightPlanOptions MakeFlightOptions(const SyntheticBlockOptions& o) {
  FlightPlanOptions f;
  f.flight_height_m = o.flight_height_m;
  f.forward_overlap = o.forward_overlap;
  f.side_overlap = o.side_overlap;
  f.image_width = o.image_width;
  f.image_height = o.image_height;
  f.focal_px = o.focal_px;
  f.rig = o.rig;
  f.oblique_tilt_deg = o.oblique_tilt_deg;
  f.pose_jitter_deg = o.pose_jitter_deg;
  f.position_jitter_m = o.position_jitter_m;
  f.seed = DeriveSeed(o.seed, 1);
  FitExtentToImageCount(o.num_images, &f);
  return f;
}

// Builds keypoints (observations + distractors, shuffled), the ground-truth images and points.
void BuildImagesAndTracks(const SyntheticBlockOptions& o, const std::vector<SurfacePoint>& pts,
                          const std::vector<std::vector<Observation>>& obs, SyntheticBlock* block) {
  Reconstruction& gt = block->ground_truth;
  std::vector<std::vector<TrackElement>> tracks(pts.size());
  for (size_t i = 0; i < obs.size(); ++i) {
    const PlannedImage& pl = block->flight.images[i];
    const image_t image_id = static_cast<image_t>(i + 1);
    const Camera& cam = gt.cameras.at(static_cast<camera_t>(pl.rig_slot + 1));
    Rng rng = MakeRng(o.seed, 0xD15C0000ULL + i);
    const int n_distract = RandomRound(o.distractor_ratio * obs[i].size(), &rng);
    std::vector<uint32_t> order(obs[i].size() + n_distract);
    std::iota(order.begin(), order.end(), 0u);
    for (size_t k = order.size(); k > 1; --k) std::swap(order[k - 1], order[rng() % k]);
    Image im;
    im.image_id = image_id;
    im.camera_id = cam.camera_id;
    im.name = pl.name;
    im.registered = true;
    im.cam_from_world = pl.cam_from_world;
    im.points2D.resize(order.size());
    for (size_t k = 0; k < order.size(); ++k) {
      const uint32_t src = order[k];
      if (src < obs[i].size()) {
        im.points2D[k].xy = obs[i][src].xy;
        tracks[obs[i][src].point].push_back({image_id, static_cast<point2D_t>(k)});
      } else {
        im.points2D[k].xy = Eigen::Vector2d((cam.width - 1) * Uniform01(&rng), (cam.height - 1) * Uniform01(&rng));
      }
    }
    MapperImage& mi = block->input.images[image_id];
    mi.image_id = image_id;
    mi.camera_id = cam.camera_id;
    mi.name = pl.name;
    mi.keypoints.reserve(im.points2D.size());
    for (const auto& p : im.points2D) mi.keypoints.push_back(p.xy);
    block->stats.num_keypoints += im.points2D.size();
    gt.images[image_id] = std::move(im);
  }
  for (size_t p = 0; p < pts.size(); ++p) {
    if (tracks[p].size() < 2) continue;
    const point3D_t id = AddPoint3D(&gt, pts[p].xyz, std::move(tracks[p]));
    const Eigen::Vector3d c = 255.0 * block->terrain.Albedo(pts[p].xyz);
    gt.points3D[id].color = c.array().round().cast<uint8_t>().matrix();
  }
}

// Matches of every pair sharing >= min_pair_matches true points, plus wrong matches.
void BuildPairs(const SyntheticBlockOptions& o, SyntheticBlock* block) {
  const Reconstruction& gt = block->ground_truth;
  std::unordered_map<image_pair_t, std::vector<FeatureMatch>> pair_matches;
  std::vector<point3D_t> ids;
  ids.reserve(gt.points3D.size());
  for (const auto& kv : gt.points3D) ids.push_back(kv.first);
  std::sort(ids.begin(), ids.end());
  for (point3D_t id : ids) {
    const auto& track = gt.points3D.at(id).track;
    for (size_t a = 0; a < track.size(); ++a)
      for (size_t b = a + 1; b < track.size(); ++b) {
        TrackElement e1 = track[a], e2 = track[b];
        if (e1.image_id > e2.image_id) std::swap(e1, e2);
        pair_matches[PairId(e1.image_id, e2.image_id)].push_back({e1.point2D_idx, e2.point2D_idx});
      }
  }
  std::vector<image_pair_t> pair_ids;
  for (const auto& kv : pair_matches)
    if (kv.second.size() >= static_cast<size_t>(o.min_pair_matches)) pair_ids.push_back(kv.first);
  std::sort(pair_ids.begin(), pair_ids.end());
  block->input.pairs.resize(pair_ids.size());
  for (size_t k = 0; k < pair_ids.size(); ++k) {
    const auto [id1, id2] = PairIdToImages(pair_ids[k]);
    MapperPair& mp = block->input.pairs[k];
    mp.image_id1 = id1;
    mp.image_id2 = id2;
    mp.matches = std::move(pair_matches[pair_ids[k]]);
    const size_t n_true = mp.matches.size();
    Rng rng = MakeRng(o.seed, DeriveSeed(0x0A1B2C3DULL, pair_ids[k]));
    // One-to-one wrong matches among keypoints not matched in this pair.
    const size_t n1 = gt.images.at(id1).points2D.size(), n2 = gt.images.at(id2).points2D.size();
    std::vector<char> used1(n1, 0), used2(n2, 0);
    for (const auto& m : mp.matches) used1[m.idx1] = used2[m.idx2] = 1;
    std::vector<point2D_t> free1, free2;
    for (size_t i = 0; i < n1; ++i) if (!used1[i]) free1.push_back(static_cast<point2D_t>(i));
    for (size_t i = 0; i < n2; ++i) if (!used2[i]) free2.push_back(static_cast<point2D_t>(i));
    const double want = n_true * o.outlier_ratio / (1 - o.outlier_ratio);
    const size_t n_out = std::min<size_t>({static_cast<size_t>(RandomRound(want, &rng)), free1.size(), free2.size()});
    for (size_t i = 0; i < n_out; ++i) {
      std::swap(free1[i], free1[i + rng() % (free1.size() - i)]);
      std::swap(free2[i], free2[i + rng() % (free2.size() - i)]);
      mp.matches.push_back({free1[i], free2[i]});
    }
    for (size_t i = mp.matches.size(); i > 1; --i) std::swap(mp.matches[i - 1], mp.matches[rng() % i]);
    block->stats.num_true_matches += n_true;
    block->stats.num_outlier_matches += n_out;
  }
  block->stats.num_pairs = block->input.pairs.size();
}

}  // namespace

SyntheticBlock GenerateSyntheticBlock(const SyntheticBlockOptions& o) {
  o.Check();
  Timer timer;
  SyntheticBlock block;
  block.options = o;
  block.flight = PlanFlight(MakeFlightOptions(o));
  block.gsd_m = o.flight_height_m / o.focal_px;
  block.ground_truth.cameras = MakeCameras(o);
  block.input.cameras = block.ground_truth.cameras;
  const size_t n_images = block.flight.images.size();
  // Area seen by any image (on the ground slab), then terrain and surface points there.
  const double z_lo = -0.5 * o.terrain.relief_m, z_hi = 0.5 * o.terrain.relief_m + o.terrain.max_building_height_m;
  Box2d area;
  for (const auto& pl : block.flight.images) {
    const Box2d fp = ImageFootprint(block.ground_truth.cameras.at(pl.rig_slot + 1), pl.cam_from_world, z_lo, z_hi);
    area.Extend(fp.lo);
    area.Extend(fp.hi);
  }
  block.terrain = MakeBlockTerrain(o, area);
  const double nadir_footprint_m2 = block.flight.footprint_along_m * block.flight.footprint_across_m;
  Rng rng = MakeRng(o.seed, 2);
  const std::vector<SurfacePoint> pts =
      SampleSurface(block.terrain, area, o.points_per_image / nadir_footprint_m2, &rng);
  const PointIndex index(pts, area);
  std::vector<std::vector<Observation>> obs(n_images);
  ParallelFor(0, n_images, o.num_threads, [&](size_t i) {
    const PlannedImage& pl = block.flight.images[i];
    Rng image_rng = MakeRng(o.seed, 0x0B5E0000ULL + i);
    obs[i] = ObserveImage(o, block.terrain, block.ground_truth.cameras.at(pl.rig_slot + 1), pl.cam_from_world, pts,
                          index, &image_rng);
  });
  BuildImagesAndTracks(o, pts, obs, &block);
  UpdateReprojectionErrors(&block.ground_truth);
  BuildPairs(o, &block);
  block.stats.num_images = n_images;
  block.stats.num_points3D = block.ground_truth.points3D.size();
  block.stats.num_observations = NumObservations(block.ground_truth);
  block.stats.seconds = timer.ElapsedSeconds();
  return block;
}

namespace {

Eigen::Matrix3d CrossMatrix(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

Eigen::Matrix3d Intrinsics(const Camera& c) {
  Eigen::Matrix3d k;
  k << c.fx(), 0, c.cx(), 0, c.fy(), c.cy(), 0, 0, 1;
  return k;
}

// Descriptor rows: observations of one 3D point share a base vector (values 0..127 + 64) with
// +-6 of noise; everything else is uniform noise. Deterministic in (seed, point, image).
Descriptors MakeDescriptors(const Image& image, uint64_t seed) {
  Descriptors d(image.points2D.size(), 128);
  for (size_t k = 0; k < image.points2D.size(); ++k) {
    const Point2D& p = image.points2D[k];
    Rng noise = MakeRng(seed, DeriveSeed(image.image_id, k));
    if (p.HasPoint3D()) {
      Rng base = MakeRng(seed, DeriveSeed(0xBA5EULL, p.point3D_id));
      for (int j = 0; j < 128; ++j) {
        const int v = static_cast<int>(base() % 128) + 64 + static_cast<int>(noise() % 13) - 6;
        d(k, j) = static_cast<uint8_t>(std::clamp(v, 0, 255));
      }
    } else {
      for (int j = 0; j < 128; ++j) d(k, j) = static_cast<uint8_t>(noise() % 256);
    }
  }
  return d;
}

}  // namespace

void WriteSyntheticBlockToDatabase(const SyntheticBlock& block, Database* database) {
  PSFM_CHECK(database != nullptr);
  const Reconstruction& gt = block.ground_truth;
  const uint64_t seed = DeriveSeed(block.options.seed, 0xDB);
  DatabaseTransaction transaction(database);
  for (const auto& [id, cam] : gt.cameras) {
    const camera_t written = database->WriteCamera(cam, true);
    PSFM_CHECK_MSG(written == id, "database assigned camera id " << written << " instead of " << id);
  }
  for (const auto& [id, im] : gt.images) {
    ImageRecord rec;
    rec.image_id = id;
    rec.name = im.name;
    rec.camera_id = im.camera_id;
    const image_t written = database->WriteImage(rec);
    PSFM_CHECK_MSG(written == id, "database assigned image id " << written << " instead of " << id);
    Rng rng = MakeRng(seed, id);
    std::vector<Keypoint> kps(im.points2D.size());
    for (size_t k = 0; k < kps.size(); ++k) {
      kps[k].x = static_cast<float>(im.points2D[k].xy.x());
      kps[k].y = static_cast<float>(im.points2D[k].xy.y());
      kps[k].scale = static_cast<float>(1.5 + 6.5 * Uniform01(&rng));
      kps[k].orientation = static_cast<float>(kPi * (2 * Uniform01(&rng) - 1));
    }
    database->WriteKeypoints(id, kps);
    database->WriteDescriptors(id, MakeDescriptors(im, seed));
  }
  for (const MapperPair& pair : block.input.pairs) {
    database->WriteMatches(pair.image_id1, pair.image_id2, pair.matches);
    const Image& im1 = gt.images.at(pair.image_id1);
    const Image& im2 = gt.images.at(pair.image_id2);
    const Rigid3d cam2_from_cam1 = im2.cam_from_world * im1.cam_from_world.Inverse();
    TwoViewGeometryRecord geom;
    geom.config = TwoViewConfig::kCalibrated;
    geom.inliers = pair.matches;
    geom.E = CrossMatrix(cam2_from_cam1.translation.normalized()) * cam2_from_cam1.rotation.toRotationMatrix();
    geom.F = Intrinsics(gt.cameras.at(im2.camera_id)).inverse().transpose() * geom.E *
             Intrinsics(gt.cameras.at(im1.camera_id)).inverse();
    database->WriteTwoViewGeometry(pair.image_id1, pair.image_id2, geom);
  }
  transaction.Commit();
}

}  // namespace psfm
