// Internal to the renderer (render.cc): the cached scene — ground height grid, building index
// and the baked, mip-mapped albedo texture — and the ray caster over it.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "synth/render.h"
#include "synth/terrain.h"

namespace psfm::render_internal {

// Ground heights on a regular grid of nodes (x0 + i cell, y0 + j cell), bilinear in between.
struct HeightGrid {
  double x0 = 0, y0 = 0, cell = 1;
  int nx = 0, ny = 0;
  std::vector<double> z;  // nx * ny, row-major in j
  double Bilinear(double x, double y) const;
  // Bilinear height and its exact gradient (dz/dx, dz/dy) inside the cell.
  double Bilinear(double x, double y, Eigen::Vector2d* gradient) const;
};

// One mip level of the RGB texture (8 bit), texel (i, j) centred at x0 + (i + 0.5) texel.
struct TextureLevel {
  int width = 0, height = 0;
  double texel = 1;
  std::vector<uint8_t> rgb;
};

class Scene {
 public:
  Scene(const Terrain& terrain, const std::vector<GroundMarker>& markers, const RenderOptions& options);

  // First hit of origin + t dir (dir unit) with the ground grid or a building box inside the
  // terrain extent; nullopt for rays that go up or leave the extent first. The ground hit is
  // unique for rays steeper than atan(1 / max_slope) from nadir (f(t) = z(t) - ground(t) is
  // then monotone), which holds for every camera of the surveys (< 70 deg). t_guess > 0 (e.g.
  // the neighbouring pixel's hit) only speeds up the Newton iterations.
  std::optional<RayHit> Cast(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_guess = -1) const;
  // Footprint-filtered albedo of ground/roof at p, footprint spanned by world vectors du, dv.
  Eigen::Vector3d FilteredAlbedo(const Eigen::Vector3d& p, const Eigen::Vector3d& du, const Eigen::Vector3d& dv) const;

  const Terrain& terrain() const { return terrain_; }
  const HeightGrid& heights() const { return heights_; }
  double texel_m() const { return levels_.empty() ? 0 : levels_[0].texel; }

 private:
  void BuildHeights();
  void BakeTexture(const std::vector<GroundMarker>& markers);
  void BuildMipLevels();
  // Ground-only hit parameter (safeguarded Newton on the bilinear grid), or nullopt.
  std::optional<double> GroundHit(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_guess) const;
  // Nearest building box entered by the ray with t in [t_begin, t_end] (2D DDA over the
  // terrain's building grid; each box lies inside its cell so the first box found is nearest).
  std::optional<RayHit> BuildingHit(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_begin,
                                    double t_end) const;
  Eigen::Vector3d Trilinear(double x, double y, double lod) const;
  Eigen::Vector3d BilinearLevel(int level, double x, double y) const;

  const Terrain& terrain_;
  RenderOptions options_;
  double min_x_ = 0, min_y_ = 0, max_x_ = 0, max_y_ = 0, min_z_ = 0, max_z_ = 0, heights_max_z_ = 0;
  HeightGrid heights_;
  std::vector<TextureLevel> levels_;
};

}  // namespace psfm::render_internal
