// SIFT features (OpenCV adapter) converted to RootSIFT and stored as uint8 like COLMAP.
//
// Keypoint ORDER: features are sorted by SIFT scale, largest first (ties: stronger response
// first), so the "top-scale N" features of an image are simply its first N rows. The
// retrieval layer relies on this (it indexes the top-scale 1500 features, as the paper does).
#pragma once

#include <vector>

#include <Eigen/Core>

#include "core/fields.h"
#include "features/database.h"
#include "features/image_reader.h"

namespace psfm {

struct SiftOptions {
  int max_num_features = 8192;     // keypoint locations kept per image (see ExtractSift)
  // Orientations kept per location (OpenCV, like COLMAP, gives a location one descriptor per
  // orientation-histogram peak within 80% of the highest). COLMAP's default is 2, so an image
  // yields up to 2 x max_num_features descriptors. 0: every descriptor counts as one feature
  // against max_num_features (OpenCV's own capping; psfm before session 6).
  int max_num_orientations = 2;
  int max_image_size = 3200;       // images larger than this (max side, pixels) are downscaled
                                   // before detection; keypoints are mapped back to full size
  // OpenCV contrastThreshold: a keypoint needs |DoG| >= contrast_threshold / num_octave_layers
  // (image in [0, 1]). 0.02 is COLMAP's peak threshold (0.02 / 3 layers = 0.0067); OpenCV's own
  // default 0.04 is twice as strict.
  double contrast_threshold = 0.02;
  // Adaptive threshold: when fewer than max_num_features keypoints pass contrast_threshold, the
  // strongest (by |DoG|) of those down to this lower threshold fill up to max_num_features.
  // Equal to contrast_threshold: no adaptation.
  double min_contrast_threshold = 0.005;
  double edge_threshold = 10;      // OpenCV edgeThreshold (principal curvature ratio)
  int num_octave_layers = 3;       // scales per octave
  double sigma = 1.6;              // Gaussian sigma of the first octave, pixels
  void Check() const;              // throws InputError naming the bad field
};

// The field list (core/fields.h): the CLI flags (tools/field_flags.h), round-trip test.
PSFM_VISIT_FIELDS(SiftOptions) {
  PSFM_FIELD(max_num_features);
  PSFM_FIELD(max_num_orientations);
  PSFM_FIELD(max_image_size);
  PSFM_FIELD(contrast_threshold);
  PSFM_FIELD(min_contrast_threshold);
  PSFM_FIELD(edge_threshold);
  PSFM_FIELD(num_octave_layers);
  PSFM_FIELD(sigma);
}

struct SiftFeatures {
  std::vector<Keypoint> keypoints;  // full-resolution pixels, sorted by scale descending
  Descriptors descriptors;          // RootSIFT uint8, one row per keypoint
};

// Detects SIFT on a grey image and returns RootSIFT descriptors. Deterministic. Keeps the
// largest scales among keypoint locations passing contrast_threshold (as COLMAP); if those are
// fewer than max_num_features, adds the strongest of those between min_contrast_threshold and
// contrast_threshold, so an image delivers max_num_features locations whenever it has them, each
// with up to max_num_orientations descriptors.
SiftFeatures ExtractSift(const GrayImage& image, const SiftOptions& options);

// RootSIFT (Arandjelovic & Zisserman 2012) as COLMAP stores it: per row, L1-normalise, take the
// element-wise square root (the row then has unit L2 norm), then round(512 * v) clipped to
// [0, 255] (COLMAP FeatureDescriptorsToUnsignedByte). All-zero rows stay zero.
Descriptors RootSiftToUint8(const Eigen::Matrix<float, Eigen::Dynamic, 128, Eigen::RowMajor>& sift);

}  // namespace psfm
