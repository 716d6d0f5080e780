// Small exact scenes for the parallel layer's tests: a grid of nadir pinhole cameras over a
// ground with relief, every point observed by the cameras that see it, matches for every pair
// of images sharing points (keypoint k of an image is its k-th observation in both the ground
// truth and the MapperInput, so matches index both).
#pragma once

#include <vector>

#include "scene/mapper_input.h"
#include "scene/scene.h"

namespace psfm::testing {

struct ParallelSceneOptions {
  int grid_x = 4;                // cameras along x
  int grid_y = 3;                // cameras along y
  double spacing_m = 20;         // distance between neighbouring cameras, metres
  double height_m = 60;          // camera height above z = 0, metres
  double relief_m = 8;           // ground heights uniform in [0, relief], metres
  int num_points = 1500;         // ground points
  double noise_px = 0;           // Gaussian noise on the MapperInput keypoints, pixels
  int min_pair_matches = 20;     // pairs sharing fewer points get no matches
  uint64_t seed = 3;
};

struct ParallelScene {
  Reconstruction ground_truth;   // registered images, exact observations
  MapperInput input;             // same images, keypoints (noisy if asked), all true matches
};

ParallelScene MakeParallelScene(const ParallelSceneOptions& options);

// The model seen by a subset of images: those images (registered, same poses) and every point
// with at least two observations among them (tracks restricted to the subset).
Reconstruction SubModel(const Reconstruction& rec, const std::vector<image_t>& image_ids);

// Largest camera-centre distance between equal image ids registered in both models.
double MaxCenterDistance(const Reconstruction& a, const Reconstruction& b);

}  // namespace psfm::testing
