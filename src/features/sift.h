// SIFT features (OpenCV adapter) converted to RootSIFT and stored as uint8 like COLMAP.
//
// Keypoint ORDER: features are sorted by SIFT scale, largest first (ties: stronger response
// first), so the "top-scale N" features of an image are simply its first N rows. The
// retrieval layer relies on this (it indexes the top-scale 1500 features, as the paper does).
#pragma once

#include <vector>

#include <Eigen/Core>

#include "features/database.h"
#include "features/image_reader.h"

namespace psfm {

struct SiftOptions {
  int max_num_features = 8192;     // features kept per image (the largest scales), count
  int max_image_size = 3200;       // images larger than this (max side, pixels) are downscaled
                                   // before detection; keypoints are mapped back to full size
  double contrast_threshold = 0.04;  // OpenCV contrastThreshold (DoG peak, 0.04 ~ COLMAP's 0.0067/octave)
  double edge_threshold = 10;      // OpenCV edgeThreshold (principal curvature ratio)
  int num_octave_layers = 3;       // scales per octave
  double sigma = 1.6;              // Gaussian sigma of the first octave, pixels
  void Check() const;              // throws InputError naming the bad field
};

struct SiftFeatures {
  std::vector<Keypoint> keypoints;  // full-resolution pixels, sorted by scale descending
  Descriptors descriptors;          // RootSIFT uint8, one row per keypoint
};

// Detects SIFT on a grey image and returns RootSIFT descriptors. Deterministic.
SiftFeatures ExtractSift(const GrayImage& image, const SiftOptions& options);

// RootSIFT (Arandjelovic & Zisserman 2012) as COLMAP stores it: per row, L1-normalise, take the
// element-wise square root (the row then has unit L2 norm), then round(512 * v) clipped to
// [0, 255] (COLMAP FeatureDescriptorsToUnsignedByte). All-zero rows stay zero.
Descriptors RootSiftToUint8(const Eigen::Matrix<float, Eigen::Dynamic, 128, Eigen::RowMajor>& sift);

}  // namespace psfm
