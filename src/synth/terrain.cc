#include "synth/terrain.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/check.h"
#include "core/random.h"

namespace psfm {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kStreetHalfWidthM = 4.0;  // street margin on each side of a cell border
constexpr double kFaceEpsM = 0.02;         // tolerance for "on a building face"
constexpr int kNumWaves = 5;

// Uniform double in [0, 1) from a generator (53 random bits; platform independent).
double Uniform01(Rng* rng) { return static_cast<double>((*rng)() >> 11) * (1.0 / 9007199254740992.0); }

// Hash of a lattice point to [0, 1).
double LatticeValue(int64_t ix, int64_t iy, uint64_t seed) {
  const uint64_t h = DeriveSeed(seed, static_cast<uint64_t>(ix) * 0x1F1F1F1F1F1FULL ^ static_cast<uint64_t>(iy));
  return static_cast<double>(h >> 11) * (1.0 / 9007199254740992.0);
}

double Quintic(double t) { return t * t * t * (t * (t * 6 - 15) + 10); }

// Value noise in [0, 1] at (x, y) in lattice units, quintic interpolation (C2 continuous).
double ValueNoise(double x, double y, uint64_t seed) {
  const double fx = std::floor(x), fy = std::floor(y);
  const int64_t ix = static_cast<int64_t>(fx), iy = static_cast<int64_t>(fy);
  const double u = Quintic(x - fx), v = Quintic(y - fy);
  const double a = LatticeValue(ix, iy, seed), b = LatticeValue(ix + 1, iy, seed);
  const double c = LatticeValue(ix, iy + 1, seed), d = LatticeValue(ix + 1, iy + 1, seed);
  return (a + (b - a) * u) * (1 - v) + (c + (d - c) * u) * v;
}

// Fractal sum of `octaves` value-noise octaves, the coarsest with wavelength `wavelength_m`,
// halving the wavelength and multiplying the amplitude by `gain` each octave. Result in [0, 1].
double Fbm(double x, double y, double wavelength_m, int octaves, double gain, uint64_t seed) {
  double sum = 0, norm = 0, amp = 1, freq = 1.0 / wavelength_m;
  for (int o = 0; o < octaves; ++o) {
    sum += amp * ValueNoise(x * freq + 17.3 * o, y * freq - 9.1 * o, DeriveSeed(seed, o));
    norm += amp;
    amp *= gain;
    freq *= 2;
  }
  return sum / norm;
}

// Contrast stretch of a noise value around 0.5 (fbm values cluster near the middle).
double Stretch(double v, double gain) { return std::clamp(0.5 + (v - 0.5) * gain, 0.0, 1.0); }

Eigen::Vector3d Mix(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double t) { return a + (b - a) * t; }

// Ray-box slab test: the parameter interval [entry, exit] of o + t d inside the box [lo, hi],
// clipped to [t_min, t_max], or nullopt when it is empty.
std::optional<std::pair<double, double>> RayBoxInterval(const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                                                        const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                                                        double t_min, double t_max) {
  double t0 = t_min, t1 = t_max;
  for (int k = 0; k < 3; ++k) {
    if (d[k] == 0) {
      if (o[k] < lo[k] || o[k] > hi[k]) return std::nullopt;
      continue;
    }
    double a = (lo[k] - o[k]) / d[k], b = (hi[k] - o[k]) / d[k];
    if (a > b) std::swap(a, b);
    t0 = std::max(t0, a);
    t1 = std::min(t1, b);
    if (!(t0 <= t1)) return std::nullopt;
  }
  return std::make_pair(t0, t1);
}

// The entry parameter of the ray into the box within (t_min, t_max), or nullopt.
std::optional<double> RayBox(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& lo,
                             const Eigen::Vector3d& hi, double t_min, double t_max) {
  const auto interval = RayBoxInterval(o, d, lo, hi, t_min, t_max);
  if (!interval) return std::nullopt;
  return interval->first;
}

std::vector<ReliefWave> MakeWaves(const TerrainOptions& o) {
  Rng rng = MakeRng(o.seed, 1);
  std::vector<ReliefWave> waves(kNumWaves);
  double sum_amp = 0;
  for (int i = 0; i < kNumWaves; ++i) {
    const double wavelength = 60 + 340 * Uniform01(&rng);
    const double angle = 2 * kPi * Uniform01(&rng);
    waves[i].wave_vector = (2 * kPi / wavelength) * Eigen::Vector2d(std::cos(angle), std::sin(angle));
    waves[i].amplitude_m = wavelength;  // longer waves carry more relief
    waves[i].phase = 2 * kPi * Uniform01(&rng);
    sum_amp += wavelength;
  }
  for (auto& w : waves) w.amplitude_m *= 0.5 * o.relief_m / sum_amp;  // peak-to-peak <= relief_m
  return waves;
}

// Places at most one building per grid cell (seeded per cell), sunk into the ground.
void MakeBuildings(Terrain* t) {
  const TerrainOptions& o = t->options;
  const double c = o.building_cell_m;
  t->grid_origin = Eigen::Vector2d(o.min_x_m, o.min_y_m);
  t->grid_nx = static_cast<int>(std::floor((o.max_x_m - o.min_x_m) / c));
  t->grid_ny = static_cast<int>(std::floor((o.max_y_m - o.min_y_m) / c));
  t->grid_nx = std::max(t->grid_nx, 0);
  t->grid_ny = std::max(t->grid_ny, 0);
  t->cell_building.assign(static_cast<size_t>(t->grid_nx) * t->grid_ny, -1);
  const double usable = c - 2 * kStreetHalfWidthM;
  const double max_cover = (usable / c) * (usable / c);
  // Side fraction s ~ U[lo, 1]; E[s]^2 * max_cover * p = density.
  double lo = 0.45, p = o.building_density / (0.725 * 0.725 * max_cover);
  if (p > 1) {
    p = 1;
    lo = std::clamp(2 * std::sqrt(o.building_density / max_cover) - 1, 0.0, 1.0);
  }
  for (int iy = 0; iy < t->grid_ny; ++iy) {
    for (int ix = 0; ix < t->grid_nx; ++ix) {
      const size_t cell = static_cast<size_t>(iy) * t->grid_nx + ix;
      Rng rng = MakeRng(o.seed, 1000 + cell);
      if (Uniform01(&rng) >= p) continue;
      const double sx = usable * (lo + (1 - lo) * Uniform01(&rng));
      const double sy = usable * (lo + (1 - lo) * Uniform01(&rng));
      Building b;
      b.min_xy.x() = t->grid_origin.x() + ix * c + kStreetHalfWidthM + (usable - sx) * Uniform01(&rng);
      b.min_xy.y() = t->grid_origin.y() + iy * c + kStreetHalfWidthM + (usable - sy) * Uniform01(&rng);
      b.max_xy = b.min_xy + Eigen::Vector2d(sx, sy);
      const double height = std::max(3.0, o.max_building_height_m * (0.25 + 0.75 * Uniform01(&rng)));
      double gmin = std::numeric_limits<double>::infinity(), gmax = -gmin;
      constexpr int kSamples = 6;
      for (int a = 0; a <= kSamples; ++a) {
        for (int bb = 0; bb <= kSamples; ++bb) {
          const double g = t->GroundHeight(b.min_xy.x() + sx * a / kSamples, b.min_xy.y() + sy * bb / kSamples);
          gmin = std::min(gmin, g);
          gmax = std::max(gmax, g);
        }
      }
      const double spacing = std::max(sx, sy) / kSamples;
      b.base_z = gmin - 0.5 - t->max_slope * spacing;
      b.top_z = gmax + height;
      t->cell_building[cell] = static_cast<int>(t->buildings.size());
      t->buildings.push_back(b);
    }
  }
}

}  // namespace

void TerrainOptions::Check() const {
  if (!(max_x_m >= min_x_m)) throw InputError("TerrainOptions.max_x_m must be >= min_x_m");
  if (!(max_y_m >= min_y_m)) throw InputError("TerrainOptions.max_y_m must be >= min_y_m");
  if (!(relief_m >= 0 && relief_m < 1000)) throw InputError("TerrainOptions.relief_m must be in [0, 1000)");
  if (!(building_density >= 0 && building_density <= 0.55))
    throw InputError("TerrainOptions.building_density must be in [0, 0.55]");
  if (!(max_building_height_m >= 0)) throw InputError("TerrainOptions.max_building_height_m must be >= 0");
  if (!(building_cell_m > 2 * kStreetHalfWidthM + 2))
    throw InputError("TerrainOptions.building_cell_m must be > 10 m (streets are 8 m wide)");
}

Terrain MakeTerrain(const TerrainOptions& options) {
  options.Check();
  Terrain t;
  t.options = options;
  t.waves = MakeWaves(options);
  double sum_amp = 0;
  t.max_slope = 0;
  for (const auto& w : t.waves) {
    sum_amp += w.amplitude_m;
    t.max_slope += w.amplitude_m * w.wave_vector.norm();
  }
  t.max_ground_z = sum_amp;
  t.min_ground_z = -sum_amp;
  MakeBuildings(&t);
  t.max_top_z = t.min_ground_z;
  t.min_base_z = t.max_ground_z;
  for (const auto& b : t.buildings) {
    t.max_top_z = std::max(t.max_top_z, b.top_z);
    t.min_base_z = std::min(t.min_base_z, b.base_z);
  }
  return t;
}

double Terrain::GroundHeight(double x, double y) const {
  double h = 0;
  for (const auto& w : waves) h += w.amplitude_m * std::sin(w.wave_vector.x() * x + w.wave_vector.y() * y + w.phase);
  return h;
}

int Terrain::BuildingAt(double x, double y, double margin_m) const {
  if (grid_nx == 0 || grid_ny == 0) return -1;
  const double c = options.building_cell_m;
  const int ix = static_cast<int>(std::floor((x - grid_origin.x()) / c));
  const int iy = static_cast<int>(std::floor((y - grid_origin.y()) / c));
  if (ix < 0 || iy < 0 || ix >= grid_nx || iy >= grid_ny) return -1;
  const int b = cell_building[static_cast<size_t>(iy) * grid_nx + ix];
  if (b < 0) return -1;
  const Building& bd = buildings[b];
  if (x < bd.min_xy.x() - margin_m || x > bd.max_xy.x() + margin_m || y < bd.min_xy.y() - margin_m ||
      y > bd.max_xy.y() + margin_m)
    return -1;
  return b;
}

double Terrain::SurfaceHeight(double x, double y) const {
  const int b = BuildingAt(x, y);
  return b >= 0 ? buildings[b].top_z : GroundHeight(x, y);
}

SurfaceKind Terrain::KindAt(const Eigen::Vector3d& p) const {
  const int b = BuildingAt(p.x(), p.y(), kFaceEpsM);
  if (b < 0) return SurfaceKind::kGround;
  const Building& bd = buildings[b];
  if (p.z() >= bd.top_z - kFaceEpsM) return SurfaceKind::kRoof;
  return p.z() > GroundHeight(p.x(), p.y()) - kFaceEpsM ? SurfaceKind::kWall : SurfaceKind::kGround;
}

namespace {

// Ground part of IntersectRay: sphere tracing with the Lipschitz bound of the relief (a step of
// f / (-dz + L |dxy|) never crosses the surface), then Newton steps on f(t) = z(t) - h(x(t), y(t)).
std::optional<double> IntersectGround(const Terrain& t, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                                      double t_far) {
  const double dxy = std::hypot(d.x(), d.y());
  const double rate = -d.z() + 1.05 * t.max_slope * dxy + 1e-12;  // max decrease of f per unit t
  if (d.z() >= 0 && o.z() > t.max_ground_z) return std::nullopt;
  double s = 0;
  if (o.z() > t.max_ground_z) s = (o.z() - t.max_ground_z) / -d.z();
  auto f = [&](double tt) {
    const Eigen::Vector3d p = o + tt * d;
    return p.z() - t.GroundHeight(p.x(), p.y());
  };
  double fs = f(s);
  if (fs < 0) return s == 0 ? std::nullopt : std::optional<double>(s);  // origin under ground
  for (int it = 0; it < 4000 && s < t_far; ++it) {
    if (fs < 1e-3) break;
    if (d.z() < 0 && o.z() + s * d.z() < t.min_ground_z - 1) return std::nullopt;  // cannot happen
    s += fs / rate;
    fs = f(s);
  }
  if (!(fs < 1e-3) || s >= t_far) return std::nullopt;
  for (int it = 0; it < 4 && std::abs(fs) > 1e-10; ++it) {  // Newton refinement
    const Eigen::Vector3d p = o + s * d;
    double gx = 0, gy = 0;
    for (const auto& w : t.waves) {
      const double c = w.amplitude_m * std::cos(w.wave_vector.dot(p.head<2>()) + w.phase);
      gx += c * w.wave_vector.x();
      gy += c * w.wave_vector.y();
    }
    const double df = d.z() - gx * d.x() - gy * d.y();
    if (!(df < 0)) break;
    const double next = s - fs / df;
    if (!(next > 0)) break;
    s = next;
    fs = f(s);
  }
  return s;
}

// Building part: 2D DDA over the building grid between t_begin and t_end; boxes lie inside
// their cells, so the first box hit along the traversal is the nearest one.
std::optional<double> IntersectBuildings(const Terrain& t, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                                         double t_begin, double t_end) {
  if (t.buildings.empty()) return std::nullopt;
  const double c = t.options.building_cell_m;
  // Clip to the z-slab [min_base_z, max_top_z] and to the grid rectangle.
  const Eigen::Vector3d lo(t.grid_origin.x(), t.grid_origin.y(), t.min_base_z);
  const Eigen::Vector3d hi(t.grid_origin.x() + t.grid_nx * c, t.grid_origin.y() + t.grid_ny * c, t.max_top_z);
  const auto slab = RayBoxInterval(o, d, lo, hi, t_begin, t_end);
  if (!slab) return std::nullopt;
  const auto [t0, t1] = *slab;
  const Eigen::Vector3d p0 = o + t0 * d;
  int ix = std::clamp(static_cast<int>(std::floor((p0.x() - lo.x()) / c)), 0, t.grid_nx - 1);
  int iy = std::clamp(static_cast<int>(std::floor((p0.y() - lo.y()) / c)), 0, t.grid_ny - 1);
  const int step_x = d.x() > 0 ? 1 : -1, step_y = d.y() > 0 ? 1 : -1;
  const double inf = std::numeric_limits<double>::infinity();
  auto next_boundary = [&](int i, int step, double origin, double dk, double grid0) {
    if (dk == 0) return inf;
    const double edge = grid0 + (i + (step > 0 ? 1 : 0)) * c;
    return (edge - origin) / dk;
  };
  double tmax_x = next_boundary(ix, step_x, o.x(), d.x(), lo.x());
  double tmax_y = next_boundary(iy, step_y, o.y(), d.y(), lo.y());
  const double tdelta_x = d.x() == 0 ? inf : c / std::abs(d.x());
  const double tdelta_y = d.y() == 0 ? inf : c / std::abs(d.y());
  for (int guard = 0; guard < 4 * (t.grid_nx + t.grid_ny) + 4; ++guard) {
    const int b = t.cell_building[static_cast<size_t>(iy) * t.grid_nx + ix];
    if (b >= 0) {
      const Building& bd = t.buildings[b];
      const auto hit = RayBox(o, d, Eigen::Vector3d(bd.min_xy.x(), bd.min_xy.y(), bd.base_z),
                              Eigen::Vector3d(bd.max_xy.x(), bd.max_xy.y(), bd.top_z), t_begin, t_end);
      if (hit && *hit > t_begin) return hit;
    }
    const double t_exit = std::min(tmax_x, tmax_y);
    if (t_exit > t1) break;
    if (tmax_x < tmax_y) {
      ix += step_x;
      tmax_x += tdelta_x;
    } else {
      iy += step_y;
      tmax_y += tdelta_y;
    }
    if (ix < 0 || iy < 0 || ix >= t.grid_nx || iy >= t.grid_ny) break;
  }
  return std::nullopt;
}

}  // namespace

std::optional<Eigen::Vector3d> Terrain::IntersectRay(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir) const {
  const double n = dir.norm();
  if (!(n > 0) || !origin.allFinite() || !dir.allFinite()) return std::nullopt;
  const Eigen::Vector3d d = dir / n;
  constexpr double kFarM = 50000;
  const std::optional<double> t_ground = IntersectGround(*this, origin, d, kFarM);
  const double t_end = t_ground ? *t_ground : kFarM;
  const std::optional<double> t_box = IntersectBuildings(*this, origin, d, 1e-9, t_end);
  if (t_box) return origin + *t_box * d;
  if (t_ground) return origin + *t_ground * d;
  return std::nullopt;
}

namespace {

// Ground texture: multi-scale noise on two palettes, field patches, streets along the
// building-grid borders with dashed centre lines.
Eigen::Vector3d GroundAlbedo(const Terrain& t, double x, double y) {
  const uint64_t seed = DeriveSeed(t.options.seed, 101);
  const double detail = Stretch(Fbm(x, y, 12.0, 7, 0.6, seed), 2.6);
  const double patch = Fbm(x, y, 40.0, 3, 0.5, seed + 1);
  const Eigen::Vector3d grass(0.25, 0.45, 0.18), soil(0.55, 0.42, 0.28), dry(0.75, 0.7, 0.45);
  Eigen::Vector3d base = Mix(grass, soil, std::clamp((patch - 0.35) * 4, 0.0, 1.0));
  if (patch > 0.62) base = Mix(base, dry, 0.7);
  Eigen::Vector3d color = base * (0.35 + 1.1 * detail);
  if (!t.buildings.empty() && t.grid_nx > 0) {
    const double c = t.options.building_cell_m;
    const double u = (x - t.grid_origin.x()) / c, v = (y - t.grid_origin.y()) / c;
    const double dx = std::abs(u - std::round(u)) * c, dy = std::abs(v - std::round(v)) * c;
    const bool inside = u > -0.5 && v > -0.5 && u < t.grid_nx + 0.5 && v < t.grid_ny + 0.5;
    if (inside && std::min(dx, dy) < kStreetHalfWidthM * 0.8) {
      const double asphalt = 0.18 + 0.25 * Stretch(Fbm(x, y, 3.0, 5, 0.6, seed + 2), 2.0);
      color = Eigen::Vector3d::Constant(asphalt);
      const bool along_x = dy < dx;  // street running along x
      const double dist = along_x ? dy : dx, pos = along_x ? x : y;
      if (dist < 0.15 && std::fmod(std::abs(pos), 6.0) < 3.0) color = Eigen::Vector3d::Constant(0.92);
      if (std::abs(dist - kStreetHalfWidthM * 0.7) < 0.1) color = Eigen::Vector3d(0.9, 0.85, 0.4);
    }
  }
  return color;
}

Eigen::Vector3d RoofAlbedo(const Terrain& t, int b, double x, double y) {
  const uint64_t seed = DeriveSeed(t.options.seed, 5000 + b);
  Rng rng(seed);
  const Eigen::Vector3d palette[4] = {{0.65, 0.25, 0.2}, {0.5, 0.5, 0.52}, {0.45, 0.33, 0.25}, {0.75, 0.72, 0.68}};
  const Eigen::Vector3d base = palette[rng() % 4];
  const double detail = Stretch(Fbm(x, y, 6.0, 6, 0.65, seed), 2.4);
  const double tiles = 0.75 + 0.25 * (std::fmod(std::abs(y) * 2.0, 1.0) < 0.15 ? 0.0 : 1.0);
  Eigen::Vector3d color = base * (0.4 + 1.0 * detail) * tiles;
  // Rooftop units: dark squares on a 4 m lattice where a coarse noise is high.
  const double cx = std::floor(x / 4.0), cy = std::floor(y / 4.0);
  if (LatticeValue(static_cast<int64_t>(cx), static_cast<int64_t>(cy), seed + 3) > 0.8) {
    const double fx = x / 4.0 - cx, fy = y / 4.0 - cy;
    if (fx > 0.2 && fx < 0.7 && fy > 0.3 && fy < 0.8) color = Eigen::Vector3d::Constant(0.1 + 0.6 * detail);
  }
  return color;
}

Eigen::Vector3d WallAlbedo(const Terrain& t, int b, const Eigen::Vector3d& p) {
  const Building& bd = t.buildings[b];
  const uint64_t seed = DeriveSeed(t.options.seed, 9000 + b);
  const bool x_face = std::abs(p.x() - bd.min_xy.x()) < kFaceEpsM || std::abs(p.x() - bd.max_xy.x()) < kFaceEpsM;
  const double u = x_face ? p.y() : p.x(), v = p.z() - bd.base_z;
  const double detail = Stretch(Fbm(u, v + 100 * x_face, 5.0, 6, 0.6, seed), 2.4);
  Eigen::Vector3d color = Eigen::Vector3d(0.8, 0.72, 0.6) * (0.45 + 0.9 * detail);
  const double wu = std::fmod(std::abs(u), 3.0), wv = std::fmod(std::abs(v), 3.2);
  if (wu > 0.9 && wu < 2.1 && wv > 1.0 && wv < 2.5 && v < bd.top_z - bd.base_z - 0.8)
    color = Eigen::Vector3d(0.15, 0.2, 0.3) * (0.6 + 0.8 * detail);
  return color;
}

}  // namespace

Eigen::Vector3d Terrain::Albedo(const Eigen::Vector3d& point) const {
  Eigen::Vector3d color;
  const int b = BuildingAt(point.x(), point.y(), kFaceEpsM);
  switch (KindAt(point)) {
    case SurfaceKind::kRoof: color = RoofAlbedo(*this, b, point.x(), point.y()); break;
    case SurfaceKind::kWall: color = WallAlbedo(*this, b, point); break;
    default: color = GroundAlbedo(*this, point.x(), point.y()); break;
  }
  return color.cwiseMax(0.0).cwiseMin(1.0);
}

}  // namespace psfm
