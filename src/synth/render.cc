#include "synth/render.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <mutex>
#include <random>

#include "core/check.h"
#include "core/random.h"
#include "core/thread_pool.h"
#include "synth/render_scene.h"

namespace psfm {
namespace {


// Unit bearings (camera frame) of every pixel centre of a camera, float to halve memory.
struct BearingMap {
  int width = 0, height = 0;
  std::vector<float> xyz;
  Eigen::Vector3d At(int x, int y) const {
    const float* p = &xyz[3 * (static_cast<size_t>(y) * width + x)];
    return Eigen::Vector3d(p[0], p[1], p[2]);
  }
};

// Point where the ray dir from c meets the plane through p with normal n (p itself if parallel).
Eigen::Vector3d OnPlane(const Eigen::Vector3d& c, const Eigen::Vector3d& dir, const Eigen::Vector3d& p,
                        const Eigen::Vector3d& n) {
  const double denom = dir.dot(n);
  if (std::abs(denom) < 1e-6) return p;
  return c + dir * ((p - c).dot(n) / denom);
}

}  // namespace

void RenderOptions::Check() const {
  if (!(texel_m > 0)) throw InputError("RenderOptions.texel_m must be > 0");
  if (max_texture_dim < 16) throw InputError("RenderOptions.max_texture_dim must be >= 16");
  if (bake_supersample < 1 || bake_supersample > 4) throw InputError("RenderOptions.bake_supersample must be in 1..4");
  if (!(height_cell_m > 0)) throw InputError("RenderOptions.height_cell_m must be > 0");
  if (!(sun_direction.norm() > 0) || sun_direction.z() <= 0)
    throw InputError("RenderOptions.sun_direction must point upwards (z > 0)");
  if (!(ambient >= 0 && ambient <= 1)) throw InputError("RenderOptions.ambient must be in [0, 1]");
  if (!(gain > 0)) throw InputError("RenderOptions.gain must be > 0");
  if (!(noise_sigma_dn >= 0)) throw InputError("RenderOptions.noise_sigma_dn must be >= 0");
}

Eigen::Vector3d ShadeAlbedo(const Eigen::Vector3d& albedo, const Eigen::Vector3d& normal, const RenderOptions& options) {
  const double lambert = std::max(0.0, normal.dot(options.sun_direction.normalized()));
  return 255.0 * options.gain * (options.ambient + (1 - options.ambient) * lambert) * albedo;
}

struct TerrainRenderer::Impl {
  Impl(const Terrain& terrain, const std::vector<GroundMarker>& markers, const RenderOptions& o)
      : options(o), scene(terrain, markers, o) {}

  std::shared_ptr<const BearingMap> Bearings(const Camera& camera, int num_threads) const;
  Eigen::Vector3d PixelColour(const render_internal::Scene& s, const BearingMap& bm, const Eigen::Matrix3d& world_from_cam,
                              const Eigen::Vector3d& center, int x, int y, double* t_hint) const;

  RenderOptions options;
  render_internal::Scene scene;
  mutable std::mutex mutex;
  mutable std::map<std::vector<double>, std::shared_ptr<const BearingMap>> bearing_cache;
};

std::shared_ptr<const BearingMap> TerrainRenderer::Impl::Bearings(const Camera& camera, int num_threads) const {
  std::vector<double> key(camera.params.begin(), camera.params.end());
  key.push_back(camera.width);
  key.push_back(camera.height);
  {
    std::lock_guard<std::mutex> lock(mutex);
    auto it = bearing_cache.find(key);
    if (it != bearing_cache.end()) return it->second;
  }
  auto map = std::make_shared<BearingMap>();
  map->width = camera.width;
  map->height = camera.height;
  map->xyz.resize(3 * static_cast<size_t>(camera.width) * camera.height);
  ParallelFor(0, camera.height, num_threads, [&](size_t y) {
    for (int x = 0; x < camera.width; ++x) {
      const Eigen::Vector3d b = ImageToBearing(camera, Eigen::Vector2d(x, static_cast<double>(y)));
      float* p = &map->xyz[3 * (y * camera.width + x)];
      p[0] = static_cast<float>(b.x()), p[1] = static_cast<float>(b.y()), p[2] = static_cast<float>(b.z());
    }
  });
  std::lock_guard<std::mutex> lock(mutex);
  return bearing_cache.emplace(key, map).first->second;
}

Eigen::Vector3d TerrainRenderer::Impl::PixelColour(const render_internal::Scene& s, const BearingMap& bm,
                                                   const Eigen::Matrix3d& world_from_cam, const Eigen::Vector3d& center,
                                                   int x, int y, double* t_hint) const {
  const Eigen::Vector3d dir = (world_from_cam * bm.At(x, y)).normalized();
  const auto hit = s.Cast(center, dir, *t_hint);
  if (!hit) return 255.0 * options.gain * options.sky_rgb;
  *t_hint = hit->t;
  // Pixel footprint on the hit plane: neighbours' rays (x +- 1, y +- 1) meet the plane.
  const int xn = x + 1 < bm.width ? x + 1 : x - 1, yn = y + 1 < bm.height ? y + 1 : y - 1;
  const Eigen::Vector3d du = (OnPlane(center, world_from_cam * bm.At(xn, y), hit->point, hit->normal) - hit->point) *
                             static_cast<double>(xn - x);
  const Eigen::Vector3d dv = (OnPlane(center, world_from_cam * bm.At(x, yn), hit->point, hit->normal) - hit->point) *
                             static_cast<double>(yn - y);
  Eigen::Vector3d albedo;
  if (hit->kind == SurfaceKind::kWall) {
    albedo.setZero();
    for (int k = 0; k < 4; ++k) {
      const double a = (k & 1) ? 0.25 : -0.25, b = (k & 2) ? 0.25 : -0.25;
      albedo += s.terrain().Albedo(hit->point + a * du + b * dv);
    }
    albedo /= 4;
  } else {
    albedo = s.FilteredAlbedo(hit->point, du, dv);
  }
  return ShadeAlbedo(albedo, hit->normal, options);
}

TerrainRenderer::TerrainRenderer(const Terrain& terrain, const std::vector<GroundMarker>& markers,
                                 const RenderOptions& options) {
  options.Check();
  for (const auto& m : markers)
    if (!(m.size_m > 0)) throw InputError("GroundMarker.size_m must be > 0");
  impl_ = std::make_unique<Impl>(terrain, markers, options);
}

TerrainRenderer::~TerrainRenderer() = default;

double TerrainRenderer::texel_m() const { return impl_->scene.texel_m(); }

double TerrainRenderer::GroundZ(double x, double y) const { return impl_->scene.heights().Bilinear(x, y); }

std::optional<RayHit> TerrainRenderer::CastRay(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir) const {
  const double norm = dir.norm();
  PSFM_CHECK(norm > 0);
  auto hit = impl_->scene.Cast(origin, dir / norm);
  if (hit) hit->t /= norm;
  return hit;
}

bool TerrainRenderer::IsVisible(const Camera& camera, const Rigid3d& cam_from_world, const Eigen::Vector3d& point,
                                double margin_px, double tolerance_m, Eigen::Vector2d* pixel) const {
  Eigen::Vector2d uv;
  if (!ProjectToImage(camera, cam_from_world * point, &uv)) return false;
  if (uv.x() < margin_px || uv.y() < margin_px || uv.x() > camera.width - 1 - margin_px ||
      uv.y() > camera.height - 1 - margin_px)
    return false;
  const Eigen::Vector3d center = ProjectionCenter(cam_from_world);
  const Eigen::Vector3d dir = point - center;
  const auto hit = CastRay(center, dir / dir.norm());
  if (!hit || (hit->point - point).norm() > tolerance_m) return false;
  if (pixel != nullptr) *pixel = uv;
  return true;
}

RgbImage TerrainRenderer::Render(const Camera& camera, const Rigid3d& cam_from_world, uint64_t image_index,
                                 int num_threads) const {
  PSFM_CHECK(camera.width > 0 && camera.height > 0);
  const int threads = num_threads > 0 ? num_threads : impl_->options.num_threads;
  const auto bearings = impl_->Bearings(camera, threads);
  const BearingMap& bm = *bearings;
  const Eigen::Matrix3d world_from_cam = cam_from_world.rotation.inverse().toRotationMatrix();
  const Eigen::Vector3d center = ProjectionCenter(cam_from_world);
  const auto& scene = impl_->scene;
  const int W = camera.width, H = camera.height;
  RgbImage image;
  image.width = W;
  image.height = H;
  image.data.resize(3 * static_cast<size_t>(W) * H);
  const double sigma = impl_->options.noise_sigma_dn;
  ParallelFor(0, H, threads, [&](size_t yy) {
    const int y = static_cast<int>(yy);
    Rng rng = MakeRng(impl_->options.seed, (image_index << 24) + yy);
    std::normal_distribution<double> noise(0.0, 1.0);
    double t_hint = -1;  // previous pixel's hit distance, m
    for (int x = 0; x < W; ++x) {
      const Eigen::Vector3d c = impl_->PixelColour(scene, bm, world_from_cam, center, x, y, &t_hint);
      uint8_t* px = image.Pixel(x, y);
      for (int k = 0; k < 3; ++k) {
        const double v = c[k] + (sigma > 0 ? sigma * noise(rng) : 0.0);
        px[k] = static_cast<uint8_t>(std::lround(std::clamp(v, 0.0, 255.0)));
      }
    }
  });
  return image;
}

}  // namespace psfm
