// Test scenes for geo-referencing: a synthetic block's ground truth (world = CRS - origin),
// surveyed GCPs on its terrain with noisy image observations in a gcp_list, and an
// "unreferenced model": the ground truth with noisy poses, points and observations, mapped by a
// random similarity, as an SfM run would return it.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "geometry/rigid.h"
#include "georef/gcp.h"
#include "scene/scene.h"
#include "synth/synthetic_block.h"
#include "testing/georef_temp_dir.h"

namespace psfm::testing {

struct GeorefSceneOptions {
  int num_images = 36;              // approximate, rounded to strips by the block generator
  int points_per_image = 250;       // visible tie points per image
  double noise_px = 0.5;            // image noise on tie points and GCP observations, pixels
  double model_noise_px = 0.5;      // pose/point perturbation of the model, in pixel-equivalents
  int gcp_grid = 3;                 // GCPs on a gcp_grid x gcp_grid grid over the block
  std::string crs = "EPSG:32632";   // CRS of the surveyed coordinates
  Eigen::Vector3d crs_origin = Eigen::Vector3d(501234.5, 5001678.25, 0.0);  // world (0,0,0) in the CRS, m
  uint64_t seed = 11;
};

struct GeorefScene {
  SyntheticBlock block;              // ground truth in the world frame
  Reconstruction model;              // noisy copy, mapped by model_from_world
  Sim3d model_from_world;
  GcpList gcps;                      // CRS coordinates; points named gcp_1 ... in grid order
  std::vector<Eigen::Vector3d> gcp_world;  // the surveyed points in the world frame
  Eigen::Vector3d crs_origin = Eigen::Vector3d::Zero();
};

// Options of the synthetic block under the scene. The test calls GenerateSyntheticBlock itself
// (psfm_synth is linked by the test, not by this helper library) and passes the block in:
//   MakeGeorefScene(GenerateSyntheticBlock(GeorefBlockOptions(options)), options)
SyntheticBlockOptions GeorefBlockOptions(const GeorefSceneOptions& options);
GeorefScene MakeGeorefScene(SyntheticBlock block, const GeorefSceneOptions& options);

// Three well-spread control points of a 3 x 3 grid scene (two corners and the far edge centre).
std::vector<std::string> GeorefSpreadControlNames();

// Camera centres of the registered ground-truth images, as (lat, lon, alt) after adding
// N(0, sigma_m) per axis in the CRS; keyed by image id.
std::map<image_t, Eigen::Vector3d> GeorefSimulatedGps(const GeorefScene& scene, const std::string& crs, double sigma_m,
                                                      uint64_t seed);

}  // namespace psfm::testing
