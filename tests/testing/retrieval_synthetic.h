// Synthetic retrieval data: a grid of nadir "images" over a plane of scene points, each point
// with a fixed random RootSIFT-like descriptor; an image observes the points inside its square
// footprint (descriptor + Gaussian noise) plus clutter features of its own. Images whose
// footprints share points are the truly overlapping pairs.
#pragma once

#include <cstdint>
#include <set>
#include <utility>
#include <vector>

#include "features/database.h"

namespace psfm::testing {

struct RetrievalSceneOptions {
  int grid_cols = 8;               // images along x
  int grid_rows = 6;               // images along y
  double footprint = 1.6;          // footprint side, in units of the grid spacing
  int points_per_footprint = 300;  // mean number of scene points inside one footprint
  double clutter_fraction = 0.2;   // extra unique features, fraction of the observed ones
  double noise_sigma = 6.0;        // descriptor noise, uint8 units
  uint64_t seed = 7;
};

struct RetrievalScene {
  std::vector<image_t> image_ids;  // 1..N, row-major over the grid
  std::vector<std::vector<Keypoint>> keypoints;
  std::vector<Descriptors> descriptors;
  std::set<std::pair<image_t, image_t>> overlapping;  // (id1 < id2) sharing at least one point
};

RetrievalScene MakeRetrievalScene(const RetrievalSceneOptions& options);

// A random RootSIFT-like uint8 descriptor (sqrt of an L1-normalised positive vector, x 512).
Eigen::Matrix<uint8_t, 1, 128> RandomRootSiftDescriptor(uint64_t seed, uint64_t index);

}  // namespace psfm::testing
