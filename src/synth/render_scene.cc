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

bool Inside(const Building& b, double x, double y) {
  return x >= b.min_xy.x() && x < b.max_xy.x() && y >= b.min_xy.y() && y < b.max_xy.y();
}

// Albedo of a marker at (x, y) if one covers it.
std::optional<double> MarkerAlbedo(const std::vector<GroundMarker>& markers, double x, double y) {
  for (const auto& m : markers) {
    const double dx = x - m.center_xy.x(), dy = y - m.center_xy.y(), h = 0.5 * m.size_m;
    if (std::abs(dx) >= h || std::abs(dy) >= h) continue;
    return ((dx >= 0) == (dy >= 0)) ? kMarkerWhite : kMarkerBlack;
  }
  return std::nullopt;
}

}  // namespace

double HeightGrid::Node(int i, int j) const {
  i = std::clamp(i, 0, nx - 1);
  j = std::clamp(j, 0, ny - 1);
  return z[static_cast<size_t>(j) * nx + i];
}

double HeightGrid::Bilinear(double x, double y) const {
  const double u = std::clamp((x - x0) / cell, 0.0, nx - 1.0), v = std::clamp((y - y0) / cell, 0.0, ny - 1.0);
  const int i = std::min(static_cast<int>(u), nx - 2), j = std::min(static_cast<int>(v), ny - 2);
  const double fu = u - i, fv = v - j;
  const double* row0 = &z[static_cast<size_t>(j) * nx + i];
  const double* row1 = row0 + nx;
  return (1 - fv) * ((1 - fu) * row0[0] + fu * row0[1]) + fv * ((1 - fu) * row1[0] + fu * row1[1]);
}

Eigen::Vector2d HeightGrid::Gradient(double x, double y) const {
  const double u = std::clamp((x - x0) / cell, 0.0, nx - 1.0), v = std::clamp((y - y0) / cell, 0.0, ny - 1.0);
  const int i = std::min(static_cast<int>(u), nx - 2), j = std::min(static_cast<int>(v), ny - 2);
  const double fu = u - i, fv = v - j;
  auto node_grad = [&](int a, int b) {
    return Eigen::Vector2d((Node(a + 1, b) - Node(a - 1, b)) / (2 * cell), (Node(a, b + 1) - Node(a, b - 1)) / (2 * cell));
  };
  return (1 - fv) * ((1 - fu) * node_grad(i, j) + fu * node_grad(i + 1, j)) +
         fv * ((1 - fu) * node_grad(i, j + 1) + fu * node_grad(i + 1, j + 1));
}

Scene::Scene(const Terrain& terrain, const std::vector<GroundMarker>& markers, const RenderOptions& options)
    : terrain_(terrain), options_(options) {
  const auto& o = terrain.options;
  min_x_ = o.min_x_m, min_y_ = o.min_y_m, max_x_ = o.max_x_m, max_y_ = o.max_y_m;
  if (!(max_x_ > min_x_ && max_y_ > min_y_))
    throw InputError("renderer: the terrain extent is empty (TerrainOptions min/max_x_m, min/max_y_m)");
  BuildHeights();
  BuildBuildingIndex();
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
  max_z_ = *std::max_element(g.z.begin(), g.z.end());
  for (const auto& b : terrain_.buildings) max_z_ = std::max(max_z_, b.top_z);
}

void Scene::BuildBuildingIndex() {
  auto& ix = index_;
  ix.cell = 4.0;  // m; buildings are several metres wide
  ix.x0 = min_x_, ix.y0 = min_y_;
  ix.nx = static_cast<int>(std::ceil((max_x_ - min_x_) / ix.cell)) + 1;
  ix.ny = static_cast<int>(std::ceil((max_y_ - min_y_) / ix.cell)) + 1;
  std::vector<std::vector<int>> cells(static_cast<size_t>(ix.nx) * ix.ny);
  for (size_t k = 0; k < terrain_.buildings.size(); ++k) {
    const auto& b = terrain_.buildings[k];
    const int i0 = std::clamp(static_cast<int>(std::floor((b.min_xy.x() - ix.x0) / ix.cell)), 0, ix.nx - 1);
    const int i1 = std::clamp(static_cast<int>(std::floor((b.max_xy.x() - ix.x0) / ix.cell)), 0, ix.nx - 1);
    const int j0 = std::clamp(static_cast<int>(std::floor((b.min_xy.y() - ix.y0) / ix.cell)), 0, ix.ny - 1);
    const int j1 = std::clamp(static_cast<int>(std::floor((b.max_xy.y() - ix.y0) / ix.cell)), 0, ix.ny - 1);
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) cells[static_cast<size_t>(j) * ix.nx + i].push_back(static_cast<int>(k));
  }
  ix.start.assign(cells.size() + 1, 0);
  for (size_t c = 0; c < cells.size(); ++c) {
    ix.start[c + 1] = ix.start[c] + static_cast<int>(cells[c].size());
    ix.ids.insert(ix.ids.end(), cells[c].begin(), cells[c].end());
  }
}

Surface Scene::SurfaceAt(double x, double y) const {
  Surface s;
  s.z = heights_.Bilinear(x, y);
  const int i = static_cast<int>(std::floor((x - index_.x0) / index_.cell));
  const int j = static_cast<int>(std::floor((y - index_.y0) / index_.cell));
  if (i < 0 || j < 0 || i >= index_.nx || j >= index_.ny) return s;
  const size_t c = static_cast<size_t>(j) * index_.nx + i;
  for (int k = index_.start[c]; k < index_.start[c + 1]; ++k) {
    const Building& b = terrain_.buildings[index_.ids[k]];
    if (b.top_z > s.z && Inside(b, x, y)) {
      s.z = b.top_z;
      s.building = index_.ids[k];
    }
  }
  return s;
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
            sum += terrain_.Albedo(Eigen::Vector3d(x, y, SurfaceAt(x, y).z));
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

std::optional<RayHit> Scene::Cast(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_start) const {
  // Clip to the scene box.
  const Eigen::Vector3d lo(min_x_, min_y_, min_z_ - 0.01), hi(max_x_, max_y_, max_z_ + 0.01);
  double t0 = 1e-9, t1 = kInf;
  for (int a = 0; a < 3; ++a) {
    if (std::abs(d[a]) < 1e-15) {
      if (o[a] < lo[a] || o[a] > hi[a]) return std::nullopt;
      continue;
    }
    double ta = (lo[a] - o[a]) / d[a], tb = (hi[a] - o[a]) / d[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  if (!(t0 < t1)) return std::nullopt;
  auto h = [&](double t) { return o.z() + t * d.z() - SurfaceAt(o.x() + t * d.x(), o.y() + t * d.y()).z; };
  double ta = std::max(t0, t_start);
  if (ta >= t1) ta = t0;
  double ha = h(ta);
  if (ha <= 0 && ta > t0) {
    ta = t0;
    ha = h(ta);
  }
  if (ha <= 0) return std::nullopt;  // enters the box under the surface (its side): no view there
  const double dxy = std::hypot(d.x(), d.y());
  const double step_h = 0.5 * heights_.cell, step_v = 0.5;  // metres
  const double dt = std::min(dxy > 1e-12 ? step_h / dxy : kInf, std::abs(d.z()) > 1e-12 ? step_v / std::abs(d.z()) : kInf);
  while (ta < t1) {
    const double tb = std::min(ta + dt, t1);
    const double hb = h(tb);
    if (hb <= 0) return Refine(o, d, ta, ha, tb, hb);
    ta = tb;
    ha = hb;
  }
  return std::nullopt;
}

RayHit Scene::Refine(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double ta, double ha, double tb,
                     double hb) const {
  auto h = [&](double t) { return o.z() + t * d.z() - SurfaceAt(o.x() + t * d.x(), o.y() + t * d.y()).z; };
  for (int it = 0; it < 16 && tb - ta > 1e-5; ++it) {
    const double tm = 0.5 * (ta + tb), hm = h(tm);
    if (hm <= 0) tb = tm, hb = hm; else ta = tm, ha = hm;
  }
  RayHit hit;
  const Eigen::Vector3d pb = o + tb * d;
  const Surface sb = SurfaceAt(pb.x(), pb.y());
  if (sb.building >= 0) {
    const Building& b = terrain_.buildings[sb.building];
    hit.building = sb.building;
    const double t_roof = std::abs(d.z()) > 1e-12 ? (b.top_z - o.z()) / d.z() : kInf;
    const Eigen::Vector3d pr = o + t_roof * d;
    if (t_roof >= ta - 1e-6 && t_roof <= tb + 1e-6 && Inside(b, pr.x(), pr.y())) {
      hit.kind = SurfaceKind::kRoof;
      hit.t = t_roof;
      hit.point = Eigen::Vector3d(pr.x(), pr.y(), b.top_z);
      hit.normal = Eigen::Vector3d::UnitZ();
      return hit;
    }
    // Wall: the footprint slab entered last.
    double t_wall = -kInf;
    Eigen::Vector3d normal = Eigen::Vector3d::Zero();
    for (int a = 0; a < 2; ++a) {
      if (std::abs(d[a]) < 1e-12) continue;
      const double plane = d[a] > 0 ? b.min_xy[a] : b.max_xy[a];
      const double t = (plane - o[a]) / d[a];
      if (t > t_wall) {
        t_wall = t;
        normal = Eigen::Vector3d::Zero();
        normal[a] = d[a] > 0 ? -1 : 1;
      }
    }
    if (t_wall >= ta - 1e-3 && t_wall <= tb + 1e-3) {
      hit.kind = SurfaceKind::kWall;
      hit.t = t_wall;
      hit.point = o + t_wall * d;
      hit.normal = normal;
      return hit;
    }
  }
  // Ground: linear interpolation of the height difference inside the final bracket.
  hit.building = -1;
  hit.kind = SurfaceKind::kGround;
  hit.t = ha - hb > 1e-15 ? ta + (tb - ta) * ha / (ha - hb) : tb;
  hit.point = o + hit.t * d;
  const Eigen::Vector2d g = heights_.Gradient(hit.point.x(), hit.point.y());
  hit.normal = Eigen::Vector3d(-g.x(), -g.y(), 1).normalized();
  return hit;
}

}  // namespace psfm::render_internal
