#include "synth/render_scene.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/check.h"
#include "core/thread_pool.h"

namespace psfm::render_internal {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kMarkerBlack = 0.04;  // albedo of the dark checker squares
constexpr double kMarkerWhite = 0.96;  // albedo of the bright checker squares

// Albedo of a marker at (x, y) if one covers it.
std::optional<double> MarkerAlbedo(const std::vector<GroundMarker>& markers, double x, double y) {
  for (const auto& m : markers) {
    const double dx = x - m.center_xy.x(), dy = y - m.center_xy.y(), h = 0.5 * m.size_m;
    if (std::abs(dx) >= h || std::abs(dy) >= h) continue;
    return ((dx >= 0) == (dy >= 0)) ? kMarkerWhite : kMarkerBlack;
  }
  return std::nullopt;
}

// Entry of the ray into a building box within [t_begin, t_end]: roof (top face) or wall.
std::optional<RayHit> BoxHit(const Building& b, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_begin,
                             double t_end) {
  const Eigen::Vector3d lo(b.min_xy.x(), b.min_xy.y(), b.base_z), hi(b.max_xy.x(), b.max_xy.y(), b.top_z);
  double t0 = -kInf, t1 = kInf;
  int face = -1;
  for (int a = 0; a < 3; ++a) {
    if (std::abs(d[a]) < 1e-15) {
      if (o[a] < lo[a] || o[a] > hi[a]) return std::nullopt;
      continue;
    }
    double ta = (lo[a] - o[a]) / d[a], tb = (hi[a] - o[a]) / d[a];
    if (ta > tb) std::swap(ta, tb);
    if (ta > t0) t0 = ta, face = a;
    t1 = std::min(t1, tb);
  }
  if (!(t0 <= t1) || t0 < t_begin || t0 > t_end || face < 0) return std::nullopt;
  RayHit hit;
  hit.t = t0;
  hit.point = o + t0 * d;
  hit.normal = Eigen::Vector3d::Zero();
  hit.normal[face] = d[face] > 0 ? -1 : 1;
  hit.kind = face == 2 ? SurfaceKind::kRoof : SurfaceKind::kWall;
  if (face == 2) hit.point.z() = b.top_z;
  return hit;
}

}  // namespace

double HeightGrid::Bilinear(double x, double y) const {
  const double u = std::clamp((x - x0) / cell, 0.0, nx - 1.0), v = std::clamp((y - y0) / cell, 0.0, ny - 1.0);
  const int i = std::min(static_cast<int>(u), nx - 2), j = std::min(static_cast<int>(v), ny - 2);
  const double fu = u - i, fv = v - j;
  const double* row0 = &z[static_cast<size_t>(j) * nx + i];
  const double* row1 = row0 + nx;
  return (1 - fv) * ((1 - fu) * row0[0] + fu * row0[1]) + fv * ((1 - fu) * row1[0] + fu * row1[1]);
}

double HeightGrid::Bilinear(double x, double y, Eigen::Vector2d* gradient) const {
  const double u = std::clamp((x - x0) / cell, 0.0, nx - 1.0), v = std::clamp((y - y0) / cell, 0.0, ny - 1.0);
  const int i = std::min(static_cast<int>(u), nx - 2), j = std::min(static_cast<int>(v), ny - 2);
  const double fu = u - i, fv = v - j;
  const double* row0 = &z[static_cast<size_t>(j) * nx + i];
  const double* row1 = row0 + nx;
  const double bottom = (1 - fu) * row0[0] + fu * row0[1], top = (1 - fu) * row1[0] + fu * row1[1];
  gradient->x() = ((1 - fv) * (row0[1] - row0[0]) + fv * (row1[1] - row1[0])) / cell;
  gradient->y() = (top - bottom) / cell;
  return (1 - fv) * bottom + fv * top;
}

// Exact gradient of the terrain's relief (sum of plane waves), for smooth shading normals.
Eigen::Vector2d ReliefGradient(const Terrain& terrain, double x, double y) {
  Eigen::Vector2d g = Eigen::Vector2d::Zero();
  for (const auto& w : terrain.waves)
    g += w.amplitude_m * std::cos(w.wave_vector.x() * x + w.wave_vector.y() * y + w.phase) * w.wave_vector;
  return g;
}

Scene::Scene(const Terrain& terrain, const std::vector<GroundMarker>& markers, const RenderOptions& options)
    : terrain_(terrain), options_(options) {
  const auto& o = terrain.options;
  min_x_ = o.min_x_m, min_y_ = o.min_y_m, max_x_ = o.max_x_m, max_y_ = o.max_y_m;
  if (!(max_x_ > min_x_ && max_y_ > min_y_))
    throw InputError("renderer: the terrain extent is empty (TerrainOptions min/max_x_m, min/max_y_m)");
  BuildHeights();
  BakeTexture(markers);
  BuildMipLevels();
}

void Scene::BuildHeights() {
  auto& g = heights_;
  g.cell = options_.height_cell_m;
  g.x0 = min_x_, g.y0 = min_y_;
  g.nx = static_cast<int>(std::ceil((max_x_ - min_x_) / g.cell)) + 1;
  g.ny = static_cast<int>(std::ceil((max_y_ - min_y_) / g.cell)) + 1;
  g.z.resize(static_cast<size_t>(g.nx) * g.ny);
  ParallelFor(0, g.ny, options_.num_threads, [&](size_t j) {
    for (int i = 0; i < g.nx; ++i)
      g.z[j * g.nx + i] = terrain_.GroundHeight(g.x0 + i * g.cell, g.y0 + static_cast<double>(j) * g.cell);
  });
  min_z_ = *std::min_element(g.z.begin(), g.z.end());
  heights_max_z_ = *std::max_element(g.z.begin(), g.z.end());
  max_z_ = heights_max_z_;
  for (const auto& b : terrain_.buildings) max_z_ = std::max(max_z_, b.top_z);
}

void Scene::BakeTexture(const std::vector<GroundMarker>& markers) {
  const double extent = std::max(max_x_ - min_x_, max_y_ - min_y_);
  TextureLevel level;
  level.texel = std::max(options_.texel_m, extent / options_.max_texture_dim);
  level.width = static_cast<int>(std::ceil((max_x_ - min_x_) / level.texel));
  level.height = static_cast<int>(std::ceil((max_y_ - min_y_) / level.texel));
  level.rgb.resize(3 * static_cast<size_t>(level.width) * level.height);
  const int ss = options_.bake_supersample;
  ParallelFor(0, level.height, options_.num_threads, [&](size_t j) {
    for (int i = 0; i < level.width; ++i) {
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      for (int sj = 0; sj < ss; ++sj) {
        for (int si = 0; si < ss; ++si) {
          const double x = min_x_ + (i + (si + 0.5) / ss) * level.texel;
          const double y = min_y_ + (static_cast<double>(j) + (sj + 0.5) / ss) * level.texel;
          if (const auto m = MarkerAlbedo(markers, x, y)) {
            sum += Eigen::Vector3d::Constant(*m);
          } else {
            sum += terrain_.Albedo(Eigen::Vector3d(x, y, terrain_.SurfaceHeight(x, y)));
          }
        }
      }
      uint8_t* px = &level.rgb[3 * (j * level.width + i)];
      for (int c = 0; c < 3; ++c)
        px[c] = static_cast<uint8_t>(std::lround(std::clamp(sum[c] / (ss * ss), 0.0, 1.0) * 255.0));
    }
  });
  levels_.push_back(std::move(level));
}

void Scene::BuildMipLevels() {
  while (levels_.back().width > 1 || levels_.back().height > 1) {
    const TextureLevel& prev = levels_.back();
    TextureLevel next;
    next.width = std::max(1, (prev.width + 1) / 2);
    next.height = std::max(1, (prev.height + 1) / 2);
    next.texel = 2 * prev.texel;
    next.rgb.resize(3 * static_cast<size_t>(next.width) * next.height);
    for (int j = 0; j < next.height; ++j) {
      for (int i = 0; i < next.width; ++i) {
        for (int c = 0; c < 3; ++c) {
          int sum = 0;
          for (int dj = 0; dj < 2; ++dj)
            for (int di = 0; di < 2; ++di) {
              const int pi = std::min(2 * i + di, prev.width - 1), pj = std::min(2 * j + dj, prev.height - 1);
              sum += prev.rgb[3 * (static_cast<size_t>(pj) * prev.width + pi) + c];
            }
          next.rgb[3 * (static_cast<size_t>(j) * next.width + i) + c] = static_cast<uint8_t>((sum + 2) / 4);
        }
      }
    }
    levels_.push_back(std::move(next));
  }
}

Eigen::Vector3d Scene::BilinearLevel(int level, double x, double y) const {
  const TextureLevel& t = levels_[level];
  const double u = std::clamp((x - min_x_) / t.texel - 0.5, 0.0, t.width - 1.0);
  const double v = std::clamp((y - min_y_) / t.texel - 0.5, 0.0, t.height - 1.0);
  const int i = static_cast<int>(u), j = static_cast<int>(v);
  const int i1 = std::min(i + 1, t.width - 1), j1 = std::min(j + 1, t.height - 1);
  const double fu = u - i, fv = v - j;
  const uint8_t* a = &t.rgb[3 * (static_cast<size_t>(j) * t.width + i)];
  const uint8_t* b = &t.rgb[3 * (static_cast<size_t>(j) * t.width + i1)];
  const uint8_t* c = &t.rgb[3 * (static_cast<size_t>(j1) * t.width + i)];
  const uint8_t* d = &t.rgb[3 * (static_cast<size_t>(j1) * t.width + i1)];
  Eigen::Vector3d out;
  for (int k = 0; k < 3; ++k)
    out[k] = (1 - fv) * ((1 - fu) * a[k] + fu * b[k]) + fv * ((1 - fu) * c[k] + fu * d[k]);
  return out / 255.0;
}

Eigen::Vector3d Scene::Trilinear(double x, double y, double lod) const {
  const int top = static_cast<int>(levels_.size()) - 1;
  lod = std::clamp(lod, 0.0, static_cast<double>(top));
  const int l = std::min(static_cast<int>(lod), top);
  const double f = lod - l;
  if (f < 1e-3 || l == top) return BilinearLevel(l, x, y);
  return (1 - f) * BilinearLevel(l, x, y) + f * BilinearLevel(l + 1, x, y);
}

Eigen::Vector3d Scene::FilteredAlbedo(const Eigen::Vector3d& p, const Eigen::Vector3d& du,
                                      const Eigen::Vector3d& dv) const {
  // Footprint in texels (ground plane projection); several taps along the major axis.
  const double texel = levels_[0].texel;
  const Eigen::Vector2d a = du.head<2>() / texel, b = dv.head<2>() / texel;
  const double la = a.norm(), lb = b.norm();
  const Eigen::Vector2d major = la >= lb ? a : b;
  const double lmajor = std::max(la, lb), lminor = std::max(std::min(la, lb), 1e-9);
  const int taps = std::clamp(static_cast<int>(std::ceil(lmajor / lminor - 0.01)), 1, 8);
  const double lod = std::log2(std::max(lmajor / taps, lminor));
  if (taps == 1) return Trilinear(p.x(), p.y(), lod);
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (int k = 0; k < taps; ++k) {
    const double s = (k + 0.5) / taps - 0.5;
    sum += Trilinear(p.x() + s * major.x() * texel, p.y() + s * major.y() * texel, lod);
  }
  return sum / taps;
}

std::optional<double> Scene::GroundHit(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_guess) const {
  if (!(d.z() < -1e-9)) return std::nullopt;
  // Bracket between the planes z = max and z = min of the grid; f(t) = z(t) - ground(t).
  double t_lo = std::max(0.0, (o.z() - heights_max_z_ - 0.01) / -d.z());
  double t_hi = (o.z() - min_z_ + 0.01) / -d.z();
  if (!(t_hi > t_lo)) return std::nullopt;
  double t = std::clamp(t_guess > 0 ? t_guess : o.z() / -d.z(), t_lo, t_hi);  // else the mean ground z = 0
  Eigen::Vector2d g;
  for (int it = 0; it < 40; ++it) {
    const double f = o.z() + t * d.z() - heights_.Bilinear(o.x() + t * d.x(), o.y() + t * d.y(), &g);
    if (f > 0) t_lo = t; else t_hi = t;
    const double df = d.z() - g.x() * d.x() - g.y() * d.y();
    double next = df < 0 ? t - f / df : 0.5 * (t_lo + t_hi);
    if (!(next > t_lo && next < t_hi)) next = 0.5 * (t_lo + t_hi);
    const bool done = std::abs(next - t) < 1e-7;
    t = next;
    if (done || t_hi - t_lo < 1e-7) return t;
  }
  return t;
}

std::optional<RayHit> Scene::BuildingHit(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_begin,
                                         double t_end) const {
  const Terrain& tr = terrain_;
  if (tr.buildings.empty() || tr.grid_nx == 0 || tr.grid_ny == 0) return std::nullopt;
  const double c = tr.options.building_cell_m;
  // Part of the ray above the lowest base and below the highest roof.
  if (std::abs(d.z()) > 1e-12) {
    double ta = (tr.max_top_z - o.z()) / d.z(), tb = (tr.min_base_z - o.z()) / d.z();
    if (ta > tb) std::swap(ta, tb);
    t_begin = std::max(t_begin, ta);
    t_end = std::min(t_end, tb);
  }
  if (!(t_begin <= t_end)) return std::nullopt;
  const Eigen::Vector3d p0 = o + t_begin * d;
  int ix = static_cast<int>(std::floor((p0.x() - tr.grid_origin.x()) / c));
  int iy = static_cast<int>(std::floor((p0.y() - tr.grid_origin.y()) / c));
  const int sx = d.x() > 0 ? 1 : -1, sy = d.y() > 0 ? 1 : -1;
  auto boundary = [&](int i, int s, double origin, double dk, double grid0) {
    return std::abs(dk) < 1e-15 ? kInf : (grid0 + (i + (s > 0 ? 1 : 0)) * c - origin) / dk;
  };
  double tx = boundary(ix, sx, o.x(), d.x(), tr.grid_origin.x());
  double ty = boundary(iy, sy, o.y(), d.y(), tr.grid_origin.y());
  const double dtx = std::abs(d.x()) < 1e-15 ? kInf : c / std::abs(d.x());
  const double dty = std::abs(d.y()) < 1e-15 ? kInf : c / std::abs(d.y());
  for (;;) {
    if (ix >= 0 && iy >= 0 && ix < tr.grid_nx && iy < tr.grid_ny) {
      const int b = tr.cell_building[static_cast<size_t>(iy) * tr.grid_nx + ix];
      if (b >= 0) {
        if (auto hit = BoxHit(tr.buildings[b], o, d, t_begin, t_end)) {
          hit->building = b;
          return hit;
        }
      }
    }
    const double t_exit = std::min(tx, ty);
    if (t_exit > t_end) return std::nullopt;
    if (tx < ty) ix += sx, tx += dtx; else iy += sy, ty += dty;
  }
}

std::optional<RayHit> Scene::Cast(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_guess) const {
  const std::optional<double> t_ground = GroundHit(o, d, t_guess);
  if (!t_ground) return std::nullopt;
  const double t_top = std::abs(d.z()) > 1e-12 ? std::max(0.0, (max_z_ - o.z()) / d.z()) : 0.0;
  std::optional<RayHit> hit = BuildingHit(o, d, t_top, *t_ground);
  if (!hit) {
    hit.emplace();
    hit->t = *t_ground;
    hit->point = o + *t_ground * d;
    hit->kind = SurfaceKind::kGround;
    const Eigen::Vector2d g = ReliefGradient(terrain_, hit->point.x(), hit->point.y());
    hit->normal = Eigen::Vector3d(-g.x(), -g.y(), 1).normalized();
  }
  const Eigen::Vector3d& p = hit->point;
  if (p.x() < min_x_ || p.x() > max_x_ || p.y() < min_y_ || p.y() > max_y_) return std::nullopt;
  return hit;
}

}  // namespace psfm::render_internal
