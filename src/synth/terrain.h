// Procedural terrain for the synthetic surveys: a smooth height field with relief, box
// buildings on it, and a procedural albedo texture rich enough for SIFT. Shared by the
// track-level block generator and the image renderer. World frame: x east, y north, z up (m).
//
// Relief: a sum of seeded plane waves (sinusoids) with wavelengths of 60..400 m and mean 0, so
// z = 0 is the mean ground. Buildings: at most one per cell of a square grid over the extent
// (so they never overlap and streets run along the cell borders), each an axis-aligned box whose
// base is sunk below the lowest ground point of its footprint. Everything is a pure function of
// TerrainOptions (deterministic for a seed).
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "core/fields.h"

namespace psfm {

struct TerrainOptions {
  double min_x_m = 0, min_y_m = 0;  // extent; 0-size extent means "set by the flight plan"
  double max_x_m = 0, max_y_m = 0;
  double relief_m = 12;             // peak-to-peak height of the smooth relief
  double building_density = 0.3;    // fraction of the area covered by buildings (0..1)
  double max_building_height_m = 25;
  double building_cell_m = 32;      // side of the grid cell holding at most one building (m)
  uint64_t seed = 7;
  void Check() const;               // throws InputError naming the bad field
};

// The field list (core/fields.h): CLI flags, round-trip test.
PSFM_VISIT_FIELDS(TerrainOptions) {
  PSFM_FIELD(min_x_m);
  PSFM_FIELD(min_y_m);
  PSFM_FIELD(max_x_m);
  PSFM_FIELD(max_y_m);
  PSFM_FIELD(relief_m);
  PSFM_FIELD(building_density);
  PSFM_FIELD(max_building_height_m);
  PSFM_FIELD(building_cell_m);
  PSFM_FIELD(seed);
}

struct Building {
  Eigen::Vector2d min_xy, max_xy;  // axis-aligned footprint
  double base_z = 0, top_z = 0;
};

// Kind of surface a point lies on (for texturing and sampling).
enum class SurfaceKind { kGround, kRoof, kWall };

// One plane wave of the relief: amplitude * sin(wave_vector . (x, y) + phase).
struct ReliefWave {
  Eigen::Vector2d wave_vector = Eigen::Vector2d::Zero();  // rad/m
  double amplitude_m = 0;
  double phase = 0;  // rad
};

struct Terrain {
  TerrainOptions options;
  std::vector<Building> buildings;
  // Relief and building grid (filled by MakeTerrain; plain data so copies are cheap to reason about).
  std::vector<ReliefWave> waves;
  double max_slope = 0;          // Lipschitz bound of GroundHeight (m/m), for safe ray marching
  double max_ground_z = 0;       // bounds of GroundHeight (m)
  double min_ground_z = 0;
  double max_top_z = 0;          // highest roof (m); min_ground_z when there are no buildings
  double min_base_z = 0;         // lowest building base (m)
  Eigen::Vector2d grid_origin = Eigen::Vector2d::Zero();  // lower-left corner of cell (0, 0)
  int grid_nx = 0, grid_ny = 0;  // cells along x and y
  std::vector<int> cell_building;  // grid_nx * grid_ny entries (row-major in y): building index or -1

  // Ground height at (x, y) without buildings.
  double GroundHeight(double x, double y) const;
  // Surface height including building roofs.
  double SurfaceHeight(double x, double y) const;
  // First intersection of the ray origin + t dir (t > 0) with ground, roofs or walls.
  // dir need not be unit length. Precondition for a ground hit: origin above the ground.
  std::optional<Eigen::Vector3d> IntersectRay(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir) const;
  // Grey/colour albedo in [0,1]^3 at a surface point (multi-scale noise + markings).
  Eigen::Vector3d Albedo(const Eigen::Vector3d& point) const;

  // Index of the building whose footprint (grown by margin_m) contains (x, y), or -1.
  int BuildingAt(double x, double y, double margin_m = 0) const;
  // Surface kind at a surface point (roof / wall within 2 cm of a building face, else ground).
  SurfaceKind KindAt(const Eigen::Vector3d& point) const;
};

Terrain MakeTerrain(const TerrainOptions& options);

}  // namespace psfm
