// Similarity transforms between point sets: Umeyama (1991) closed form (paper Eq. 7) and a
// RANSAC estimator whose inlier residual is pluggable (3D distance, or the bidirectional
// reprojection error of Eq. 8 supplied by the merging layer).
#pragma once

#include <functional>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "geometry/ransac.h"
#include "geometry/rigid.h"

namespace psfm {

// Least-squares dst ~ scale * R * src + t over corresponding columns. Needs >= 3 non-collinear
// points; returns nullopt for degenerate input (collinear, coincident, size mismatch).
std::optional<Sim3d> EstimateSim3d(const std::vector<Eigen::Vector3d>& src, const std::vector<Eigen::Vector3d>& dst);

// Squared residual of correspondence i under dst_from_src.
using SimilarityResidual = std::function<double(const Sim3d& dst_from_src, size_t i)>;

// Residual = squared 3D distance |dst_i - T src_i|^2 (units of dst). The returned function
// refers to `src` and `dst`, which must outlive it.
SimilarityResidual PointDistanceResidual(const std::vector<Eigen::Vector3d>& src,
                                         const std::vector<Eigen::Vector3d>& dst);

// RANSAC over 3-point Umeyama samples, inliers judged by `residual` against max_error^2, final
// Umeyama fit on all inliers. residual defaults to PointDistanceResidual when empty.
RansacReport<Sim3d> EstimateSim3dRansac(const std::vector<Eigen::Vector3d>& src,
                                        const std::vector<Eigen::Vector3d>& dst, const RansacOptions& options,
                                        SimilarityResidual residual = {});

}  // namespace psfm
