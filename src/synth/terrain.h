// Procedural terrain for the synthetic surveys: a smooth height field with relief, box
// buildings on it, and a procedural albedo texture rich enough for SIFT. Shared by the
// track-level block generator and the image renderer. World frame: x east, y north, z up (m).
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>

namespace psfm {

struct TerrainOptions {
  double min_x_m = 0, min_y_m = 0;  // extent; 0-size extent means "set by the flight plan"
  double max_x_m = 0, max_y_m = 0;
  double relief_m = 12;             // peak-to-peak height of the smooth relief
  double building_density = 0.3;    // fraction of the area covered by buildings (0..1)
  double max_building_height_m = 25;
  uint64_t seed = 7;
};

struct Building {
  Eigen::Vector2d min_xy, max_xy;  // axis-aligned footprint
  double base_z = 0, top_z = 0;
};

struct Terrain {
  TerrainOptions options;
  std::vector<Building> buildings;
  // Ground height at (x, y) without buildings.
  double GroundHeight(double x, double y) const;
  // Surface height including building roofs.
  double SurfaceHeight(double x, double y) const;
  // First intersection of the ray origin + t dir (t > 0) with ground, roofs or walls.
  std::optional<Eigen::Vector3d> IntersectRay(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir) const;
  // Grey/colour albedo in [0,1]^3 at a surface point (multi-scale noise + markings).
  Eigen::Vector3d Albedo(const Eigen::Vector3d& point) const;
};

Terrain MakeTerrain(const TerrainOptions& options);

}  // namespace psfm
