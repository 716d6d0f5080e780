// Small synthetic scenes for the mapper tests (no dependency on the synth layer): a grid of
// nadir cameras over random ground points, exact ground truth, noisy observations and
// MapperInput matches with a fraction of random outlier matches. Deterministic for a seed.
#pragma once

#include <cstdint>

#include "scene/mapper_input.h"
#include "scene/scene.h"

namespace psfm::testing {

struct MapperSceneOptions {
  int grid_x = 4, grid_y = 3;      // cameras along x and y
  double spacing_m = 20;           // camera spacing, metres
  double height_m = 100;           // flight height, metres
  int num_points = 2000;           // ground points (uniform over the footprint)
  double relief_m = 10;            // ground height range, metres
  double noise_px = 0.5;           // observation noise, pixels
  double outlier_ratio = 0;        // fraction of random matches added per pair
  int min_pair_matches = 20;       // pairs with fewer shared points are not listed
  bool distortion = true;          // Brown distortion on the camera
  uint64_t seed = 1;
};

struct MapperScene {
  Reconstruction truth;  // registered images with true poses, true points and tracks
  MapperInput input;     // keypoints = noisy projections (plus unmatched clutter)
};

MapperScene MakeMapperScene(const MapperSceneOptions& options);

// Camera-centre RMSE (metres) after a least-squares similarity alignment of `model` to
// `truth` on the common registered images (Umeyama). Infinity if fewer than 3 common images.
double AlignedCenterRmse(const Reconstruction& truth, const Reconstruction& model);

}  // namespace psfm::testing
