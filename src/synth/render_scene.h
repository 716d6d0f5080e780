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
  double Node(int i, int j) const;
  double Bilinear(double x, double y) const;
  // Gradient (dz/dx, dz/dy), central differences at the nodes, bilinearly interpolated.
  Eigen::Vector2d Gradient(double x, double y) const;
};

// Buildings overlapping each cell of a regular grid (CSR lists).
struct BuildingIndex {
  double x0 = 0, y0 = 0, cell = 1;
  int nx = 0, ny = 0;
  std::vector<int> start;  // nx * ny + 1 offsets into ids
  std::vector<int> ids;
};

// One mip level of the RGB texture (8 bit), texel (i, j) centred at x0 + (i + 0.5) texel.
struct TextureLevel {
  int width = 0, height = 0;
  double texel = 1;
  std::vector<uint8_t> rgb;
};

struct Surface {
  double z = 0;
  int building = -1;
};

class Scene {
 public:
  Scene(const Terrain& terrain, const std::vector<GroundMarker>& markers, const RenderOptions& options);

  Surface SurfaceAt(double x, double y) const;
  // First hit of origin + t dir (dir unit) with t >= t_start (a hint: a start found to be
  // under the surface restarts from the scene entry).
  std::optional<RayHit> Cast(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_start) const;
  // Footprint-filtered albedo of ground/roof at p, footprint spanned by world vectors du, dv.
  Eigen::Vector3d FilteredAlbedo(const Eigen::Vector3d& p, const Eigen::Vector3d& du, const Eigen::Vector3d& dv) const;

  const Terrain& terrain() const { return terrain_; }
  const HeightGrid& heights() const { return heights_; }
  double texel_m() const { return levels_.empty() ? 0 : levels_[0].texel; }

 private:
  void BuildHeights();
  void BuildBuildingIndex();
  void BakeTexture(const std::vector<GroundMarker>& markers);
  void BuildMipLevels();
  RayHit Refine(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double ta, double ha, double tb, double hb) const;
  Eigen::Vector3d Trilinear(double x, double y, double lod) const;
  Eigen::Vector3d BilinearLevel(int level, double x, double y) const;

  const Terrain& terrain_;
  RenderOptions options_;
  double min_x_ = 0, min_y_ = 0, max_x_ = 0, max_y_ = 0, min_z_ = 0, max_z_ = 0;
  HeightGrid heights_;
  BuildingIndex index_;
  std::vector<TextureLevel> levels_;
};

}  // namespace psfm::render_internal
