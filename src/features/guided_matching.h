// Guided matching: re-matching two images' features under a verified two-view geometry.
//
// The putative matcher applies Lowe's ratio test against the second-nearest descriptor in the
// whole other image, so a feature whose second-nearest lies far from where its match must be
// (repeated texture, a second SIFT orientation, large images) is dropped although the geometry
// says where its match is. Here, for every feature of image 1, the candidates are the features of
// image 2 within max_error_px of its epipolar line (F) or of its transfer (H), and the same way
// back; the ratio test, the distance test and the cross check are run among those candidates
// only. Candidates come from an index of image 2's points about the epipole (guided_candidates.h),
// so the cost is about the number of features times the number of features in one epipolar band
// (a few dozen), a small fraction of the putative matcher's all-pairs product.
//
// Coordinates are undistorted pixels (geometry/two_view.h UndistortedPixels), the frame in
// which VerifyTwoView's F and H are estimated.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "core/fields.h"
#include "features/database.h"

namespace psfm {

struct GuidedMatchingOptions {
  double max_error_px = 4.0;  // epipolar distance (F) or transfer error (H), in both images
  double max_ratio = 0.8;     // ratio test among the geometric candidates
  double max_distance = 0.7;  // unit-norm descriptor distance, as FeatureMatchingOptions
  bool cross_check = true;    // the match must also be the best candidate the other way
  void Check() const;         // throws InputError naming the bad field
};

// The field list (core/fields.h): round-trip test.
PSFM_VISIT_FIELDS(GuidedMatchingOptions) {
  PSFM_FIELD(max_error_px);
  PSFM_FIELD(max_ratio);
  PSFM_FIELD(max_distance);
  PSFM_FIELD(cross_check);
}

// The geometry the matches must satisfy: x2^T F x1 = 0 (use_homography = false) or x2 ~ H x1.
struct GuidedGeometry {
  bool use_homography = false;
  Eigen::Matrix3d F = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
};

// One-to-one matches (idx1 sorted) of image 1's features to image 2's under `geometry`.
// points1/points2: undistorted pixels, one per descriptor row.
std::vector<FeatureMatch> GuidedMatches(const std::vector<Eigen::Vector2d>& points1, const Descriptors& descriptors1,
                                        const std::vector<Eigen::Vector2d>& points2, const Descriptors& descriptors2,
                                        const GuidedGeometry& geometry, const GuidedMatchingOptions& options);

}  // namespace psfm
