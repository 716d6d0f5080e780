// Image renderer for the synthetic UAV surveys: a ray caster over the procedural Terrain
// (synth/terrain.h, the single source of the scene) with Brown-distorted cameras
// (geometry/camera.h), Lambertian shading, anti-aliased texturing and sensor noise.
//
// Per pixel centre p: bearing b = ImageToBearing(camera, p) (cam frame) -> world ray
// x(t) = C + t R^T b, C = ProjectionCenter(cam_from_world) -> first hit with the surface
// (ground height field, box buildings' roofs and walls) -> albedo -> shading -> 8-bit RGB.
//
// Speed: the scene is cached once per renderer: ground heights on a fine grid (bilinear), and
// the albedo of ground and roofs baked into an orthographic texture with a mip-map. The ground
// hit is a safeguarded Newton solve started from the previous pixel's hit; buildings are found
// by a 2D DDA over the terrain's building grid; bearings are cached per camera.
// Anti-aliasing: the texture is filtered by the pixel footprint (anisotropic, several
// trilinear taps along the footprint's major axis), so the high-frequency albedo does not
// alias and looks the same from every view; walls take the mean of 4 albedo samples over
// the footprint. The baked texture is identical for all views, so the images are
// photo-consistent up to shading-independent sensor noise.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "core/fields.h"
#include "geometry/camera.h"
#include "geometry/rigid.h"
#include "synth/terrain.h"

namespace psfm {

struct RenderOptions {
  double texel_m = 0.04;               // baked albedo texture resolution, metres per texel
  int max_texture_dim = 12000;         // texels per side; texel_m is coarsened for large extents
  int bake_supersample = 1;            // albedo samples per texel side when baking (1..4)
  double height_cell_m = 0.5;          // resolution of the cached ground height grid, metres
  Eigen::Vector3d sun_direction{0.35, -0.25, 0.9};  // towards the sun, world frame (normalized)
  double ambient = 0.35;               // share of ambient light in the shading (0..1)
  double gain = 1.0;                   // exposure: colour = 255 * gain * albedo * shading
  double noise_sigma_dn = 1.5;         // std dev of Gaussian sensor noise, 8-bit digital numbers
  Eigen::Vector3d sky_rgb{0.75, 0.82, 0.92};  // colour of rays that miss the terrain (0..1)
  int num_threads = 0;                 // threads for baking / per-image rows (<= 0: all cores)
  uint64_t seed = 1;                   // seed of the sensor noise
  void Check() const;                  // throws InputError naming the bad field
};

// The field list (core/fields.h): CLI flags, round-trip test.
PSFM_VISIT_FIELDS(RenderOptions) {
  PSFM_FIELD(texel_m);
  PSFM_FIELD(max_texture_dim);
  PSFM_FIELD(bake_supersample);
  PSFM_FIELD(height_cell_m);
  PSFM_FIELD(sun_direction);
  PSFM_FIELD(ambient);
  PSFM_FIELD(gain);
  PSFM_FIELD(noise_sigma_dn);
  PSFM_FIELD(sky_rgb);
  PSFM_FIELD(num_threads);
  PSFM_FIELD(seed);
}

// A ground control target painted into the texture: a black/white 2x2 checker square centred
// on center_xy (the GCP position), axis-aligned, side size_m, on the ground surface.
struct GroundMarker {
  Eigen::Vector2d center_xy = Eigen::Vector2d::Zero();  // world x, y (m)
  double size_m = 1.5;                                   // side of the square (m)
};

// 8-bit RGB image, row-major, 3 bytes per pixel (R, G, B).
struct RgbImage {
  int width = 0, height = 0;
  std::vector<uint8_t> data;
  const uint8_t* Pixel(int x, int y) const { return &data[3 * (static_cast<size_t>(y) * width + x)]; }
  uint8_t* Pixel(int x, int y) { return &data[3 * (static_cast<size_t>(y) * width + x)]; }
};

struct RayHit {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();   // world (m)
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ(); // unit surface normal, world
  double t = 0;                                      // ray parameter (distance for unit dir), m
  SurfaceKind kind = SurfaceKind::kGround;
  int building = -1;                                 // index into Terrain::buildings, or -1
};

// Lambertian shading of an albedo (0..1 per channel) for a unit normal: returns the linear
// colour 255 * gain * albedo * (ambient + (1 - ambient) max(0, n . sun)), before noise and
// rounding (digital numbers, may exceed 255).
Eigen::Vector3d ShadeAlbedo(const Eigen::Vector3d& albedo, const Eigen::Vector3d& normal,
                            const RenderOptions& options);

class TerrainRenderer {
 public:
  // Caches heights, the building index and the baked texture (with the markers painted in)
  // of `terrain`, which must outlive the renderer. Throws InputError for bad options or an
  // empty terrain extent.
  TerrainRenderer(const Terrain& terrain, const std::vector<GroundMarker>& markers, const RenderOptions& options);
  ~TerrainRenderer();
  TerrainRenderer(const TerrainRenderer&) = delete;
  TerrainRenderer& operator=(const TerrainRenderer&) = delete;

  // Renders the view of `camera` at `cam_from_world`. The noise stream is (options.seed,
  // image_index), so the result is deterministic and independent of the thread count.
  // num_threads overrides options.num_threads when > 0.
  RgbImage Render(const Camera& camera, const Rigid3d& cam_from_world, uint64_t image_index,
                  int num_threads = 0) const;

  // First hit of the ray origin + t dir (t > 0, dir need not be unit; t is then in units of
  // |dir|) with the cached surface, the same surface the images show; nullopt if it misses.
  std::optional<RayHit> CastRay(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir) const;

  // True if world point X is inside the image (margin_px from the border) and the first
  // surface hit towards it is within tolerance_m of X (i.e. not occluded).
  bool IsVisible(const Camera& camera, const Rigid3d& cam_from_world, const Eigen::Vector3d& point,
                 double margin_px, double tolerance_m, Eigen::Vector2d* pixel) const;

  // Ground height of the cached grid at (x, y) (bilinear), metres.
  double GroundZ(double x, double y) const;
  // Texel size actually used for the baked texture (m).
  double texel_m() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace psfm
