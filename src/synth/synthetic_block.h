// Synthetic UAV blocks with exact ground truth, at track level (no images): procedural terrain
// with relief and box buildings, a lawnmower flight with a nadir camera or a five-camera
// oblique rig (nadir + four 45° cameras, as the paper's dataset 1), and per-image noisy
// observations with a given ratio of outlier matches. Deterministic for a seed.
#pragma once

#include <string>
#include <vector>

#include "features/database.h"
#include "mapper/mapper_input.h"
#include "mapper/scene.h"
#include "synth/flight_plan.h"
#include "synth/terrain.h"

namespace psfm {

// RigType (kNadir, kOblique5) is defined in synth/flight_plan.h.

struct SyntheticBlockOptions {
  int num_images = 250;            // approximate number of images (rounded to full strips)
  RigType rig = RigType::kNadir;
  double flight_height_m = 100;    // above mean ground
  double forward_overlap = 0.8;    // along-strip overlap of nadir footprints (0..1)
  double side_overlap = 0.7;       // across-strip overlap (0..1)
  int image_width = 1600;          // pixels
  int image_height = 1200;
  double focal_px = 1400;
  bool distortion = true;          // Brown distortion on the cameras
  double pose_jitter_deg = 2.0;    // random attitude perturbation (deg) per image
  double position_jitter_m = 1.0;  // random position perturbation (m)
  int points_per_image = 1500;     // approximate visible 3D points per image
  double noise_px = 0.5;           // std dev of Gaussian noise on observations
  double outlier_ratio = 0.15;     // fraction of wrong matches among each pair's matches
  int min_pair_matches = 30;       // pairs sharing fewer true points are not listed
  uint64_t seed = 1;
  TerrainOptions terrain;          // sized automatically to the flight when extent is 0
  void Check() const;              // throws InputError naming the bad field
};

struct SyntheticBlock {
  Reconstruction ground_truth;     // exact cameras, poses and 3D points (tracks = true observations)
  MapperInput input;               // noisy keypoints + matches (with outliers) for the mapper
  double gsd_m = 0;                // ground sampling distance of the nadir camera at mean height
  Terrain terrain;
};

SyntheticBlock GenerateSyntheticBlock(const SyntheticBlockOptions& options);

// Writes cameras, images, keypoints, (random) descriptors, raw matches and two-view geometries
// (config kCalibrated, inliers = all listed matches) so the block is a COLMAP-format workspace.
void WriteSyntheticBlockToDatabase(const SyntheticBlock& block, Database* database);

}  // namespace psfm
