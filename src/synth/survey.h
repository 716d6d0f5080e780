// The rendered synthetic UAV survey (`psfm synth`): a lawnmower flight (synth/flight_plan.h)
// over the procedural terrain (synth/terrain.h), rendered to real images (synth/render.h), with
// exact ground truth, ground control points painted into the scene and simulated GPS.
//
// Output directory layout (written to a temporary sibling directory, then renamed):
//   images/<name>.jpg|png       rendered images (EXIF GPS lat/lon/alt in JPEGs)
//   cameras.txt                 COLMAP cameras.txt, exact intrinsics (PINHOLE/OPENCV/FULL_OPENCV)
//   gcp_list.txt                OpenDroneMap GCP file: CRS line, then
//                               "geo_x geo_y geo_z im_x im_y image_name gcp_name" per observation
//   control.txt                 names of the control GCPs (the others are check points)
//   ground_truth/cameras.txt, images.txt, points3D.txt
//                               the exact model in the local frame (COLMAP text); the 3D points
//                               are the GCPs, observed in the images that see them
//   ground_truth/gps.txt        "name latitude longitude altitude" (deg, deg, m) of the noisy
//                               GPS positions written into EXIF, then the exact local centres
//   ground_truth/offset.txt     CRS and offset: geo = local + offset (m)
//   ground_truth/overlap_pairs.txt
//                               "name1 name2 overlap" of every pair sharing >= 10% of its
//                               footprint (synth/overlap.h): the truth for pair selection
// World frame = local frame: x east, y north, z up (m); geo = local + geo_offset in geo_crs.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/fields.h"
#include "core/progress.h"
#include "georef/gcp.h"
#include "scene/scene.h"
#include "synth/flight_plan.h"
#include "synth/render.h"
#include "synth/terrain.h"

namespace psfm {

struct SurveyOptions {
  int num_images = 60;                  // approximate number of images (rounded to full strips)
  FlightPlanOptions flight;             // rig, height, overlaps, image size, focal, jitter, seed
  TerrainOptions terrain;               // relief and buildings; the extent is set from the flight
  RenderOptions render;                 // texel_m is set from the GSD when auto_texel is true
  bool auto_texel = true;               // texel_m = texel_per_gsd * GSD (nadir, mean ground)
  double texel_per_gsd = 0.8;           // baked texel size relative to the GSD (dimensionless)
  double terrain_margin_m = 0;          // extra terrain around the footprints, m (0: automatic)
  bool distortion = true;               // Brown distortion of the cameras
  int num_gcps = 8;                     // ground control targets painted into the scene
  int num_control = 3;                  // of them listed in control.txt (well spread)
  double gcp_size_m = 1.5;              // side of the checker targets, m
  double gcp_border_px = 8;             // observations need the target centre this far inside, px
  std::string geo_crs = "EPSG:32632";   // CRS of gcp_list.txt (WGS84 / UTM 32N)
  Eigen::Vector3d geo_offset{500000.0, 5400000.0, 300.0};  // geo = local + offset, m
  double gps_sigma_horizontal_m = 1.0;  // std dev of the simulated GPS noise, east/north, m
  double gps_sigma_vertical_m = 1.5;    // std dev of the simulated GPS noise, up, m
  std::string image_format = "jpg";     // "jpg" or "png"
  int jpeg_quality = 95;                // 1..100
  bool write_exif_gps = true;           // GPS tags in the JPEGs (ignored for PNG)
  double exif_focal_scale = 1.0;        // EXIF focal = scale x true focal (1.1: a prior 10% off)
  int num_threads = 0;                  // images rendered in parallel (<= 0: all cores)
  uint64_t seed = 1;                    // flight jitter, GCP placement, GPS and sensor noise
  void Check() const;                   // throws InputError naming the bad field
};

// The field list (core/fields.h): CLI flags, round-trip test.
PSFM_VISIT_FIELDS(SurveyOptions) {
  PSFM_FIELD(num_images);
  PSFM_FIELD(flight);
  PSFM_FIELD(terrain);
  PSFM_FIELD(render);
  PSFM_FIELD(auto_texel);
  PSFM_FIELD(texel_per_gsd);
  PSFM_FIELD(terrain_margin_m);
  PSFM_FIELD(distortion);
  PSFM_FIELD(num_gcps);
  PSFM_FIELD(num_control);
  PSFM_FIELD(gcp_size_m);
  PSFM_FIELD(gcp_border_px);
  PSFM_FIELD(geo_crs);
  PSFM_FIELD(geo_offset);
  PSFM_FIELD(gps_sigma_horizontal_m);
  PSFM_FIELD(gps_sigma_vertical_m);
  PSFM_FIELD(image_format);
  PSFM_FIELD(jpeg_quality);
  PSFM_FIELD(write_exif_gps);
  PSFM_FIELD(exif_focal_scale);
  PSFM_FIELD(num_threads);
  PSFM_FIELD(seed);
}

// One simulated survey in memory (no images): everything but the pixels.
struct Survey {
  Terrain terrain;
  FlightPlan plan;
  Camera camera;                            // shared by every image (camera_id 1)
  Reconstruction ground_truth;              // cameras, exact poses, GCPs as 3D points with tracks
  GcpList gcps;                             // geo coordinates + exact image observations
  std::vector<std::string> control;         // names of the control GCPs
  std::vector<Eigen::Vector3d> gcp_local;   // local coordinates of gcps.points (same order)
  std::vector<Eigen::Vector3d> gps_lat_lon_alt;  // noisy GPS per plan image (deg, deg, m)
  std::vector<GroundMarker> markers;        // the painted targets
  double gsd_m = 0;                         // nadir ground sampling distance at z = 0, m
};

struct SurveyReport {
  bool success = false;
  std::string output_dir;
  int num_images = 0;
  int num_gcps = 0;
  int num_gcp_observations = 0;
  double gsd_m = 0;
  double texel_m = 0;
  Eigen::Vector4d terrain_extent_m = Eigen::Vector4d::Zero();  // min x, min y, max x, max y
  double bake_seconds = 0;     // scene cache and texture baking, wall clock
  double render_seconds = 0;   // rendering and encoding of all images, wall clock
  double total_seconds = 0;
};

// Plans the survey (flight, terrain, camera, GCPs and their visible observations, GPS) and
// builds the renderer's scene; `renderer` receives it when not null (it refers to
// survey->terrain, which must then stay in place).
void PlanSurvey(const SurveyOptions& options, Survey* survey, std::unique_ptr<TerrainRenderer>* renderer);

// Plans, renders and writes the survey into output_dir. Refuses (InputError) a non-empty
// existing output_dir unless overwrite; writes into a temporary sibling and renames it.
SurveyReport WriteSurvey(const SurveyOptions& options, const std::string& output_dir, bool overwrite,
                         const ProgressCallback& progress = {});

}  // namespace psfm
