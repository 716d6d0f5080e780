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
    for (const Eigen::Vector2d px : {Eigen::Vector2d(s * w, 0), Eigen::Vector2d(s * w, h), Eigen::Vector2d(0, s * h),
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

// Visible, noisy observations of one image, thinned to about points_per_image.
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
        const Eigen::Vector3d ray = sp.xyz - center;
        if (sp.normal.dot(ray) >= 0) continue;  // back face
        const auto hit = terrain.IntersectRay(center, ray);
        if (!hit || (*hit - center).norm() < ray.norm() - kOcclusionTolM) continue;
        obs.push_back({id, uv});
      }
    }
  }
  const double keep = obs.size() > static_cast<size_t>(o.points_per_image)
                          ? static_cast<double>(o.points_per_image) / obs.size() : 1.0;
  std::vector<Observation> kept;
  kept.reserve(std::min(obs.size(), static_cast<size_t>(o.points_per_image) + 64));
  for (const Observation& ob : obs) {
    if (keep < 1 && Uniform01(rng) >= keep) continue;
    const Eigen::Vector2d noisy = ob.xy + o.noise_px * Eigen::Vector2d(Gaussian(rng), Gaussian(rng));
    if (noisy.x() < 0 || noisy.y() < 0 || noisy.x() > cam.width - 1 || noisy.y() > cam.height - 1) continue;
    kept.push_back({ob.point, noisy});
  }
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
