// The feature pairs a verified two-view geometry allows: the candidate list of guided matching.
//
// For a fundamental matrix F (x2^T F x1 = 0) the pair (i, j) is a candidate when x2_j lies within
// t of the epipolar line F x1_i in image 2 and x1_i within t of F^T x2_j in image 1; for a
// homography H when |H x1_i - x2_j| <= t and |H^-1 x2_j - x1_i| <= t (pixels, both images).
//
// The epipolar lines of image 2 all pass through the epipole e2 (F^T e2 = 0), so the distance of
// x2_j to the line of x1_i is r_j |sin(phi_j - theta_i)|, with r_j, phi_j the polar coordinates
// of x2_j about e2 and theta_i the line's direction (mod pi). Image 2's points are grouped in
// rings of radius about e2 (each ring's radii within a factor 2) and sorted by phi within each
// ring; the features of image 1, sorted by theta, then sweep every ring with two pointers over
// the angular window asin(t / r_min) of the ring: the cost is the number of candidates (times
// the ring slack, < 2) plus the number of rings per feature, with no walk across the image.
// When the epipole is far away or at infinity (parallel lines) the points are sorted by their
// offset across the lines instead. The index only proposes pairs; the exact tests above decide,
// with the bounds widened by the rounding and rank-2 defect of F so that no candidate is lost.
#pragma once

#include <utility>
#include <vector>

#include <Eigen/Core>

namespace psfm {

struct GuidedGeometry;  // features/guided_matching.h

// Every candidate pair (i, j) (index into points1, index into points2), each once, grouped by i
// (all pairs of one i are consecutive) but in no particular order of i or j. Empty for a
// non-finite geometry or a singular H; a feature whose epipolar line is undefined (F x1 = 0)
// has no candidates.
std::vector<std::pair<int, int>> GuidedCandidates(const std::vector<Eigen::Vector2d>& points1,
                                                  const std::vector<Eigen::Vector2d>& points2,
                                                  const GuidedGeometry& geometry, double max_error_px);

// The same pairs by testing every (i, j), sorted: the reference of the tests.
std::vector<std::pair<int, int>> GuidedCandidatesNaive(const std::vector<Eigen::Vector2d>& points1,
                                                       const std::vector<Eigen::Vector2d>& points2,
                                                       const GuidedGeometry& geometry, double max_error_px);

}  // namespace psfm
