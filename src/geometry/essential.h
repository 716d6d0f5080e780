// Essential-matrix helpers on bearing vectors. Convention: x_cam2 = R x_cam1 + t
// (cam2_from_cam1), E = [t]x R, and corresponding unit bearings satisfy b2^T E b1 = 0.
#pragma once

#include <array>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "geometry/rigid.h"

namespace psfm {

// Skew-symmetric cross-product matrix: CrossMatrix(a) * b = a x b.
Eigen::Matrix3d CrossMatrix(const Eigen::Vector3d& a);

// E = [t]x R of a relative pose cam2_from_cam1.
Eigen::Matrix3d EssentialFromPose(const Rigid3d& cam2_from_cam1);

// The four (R, t) factorizations of an essential matrix (Hartley & Zisserman, Result 9.19):
// (R1, t), (R1, -t), (R2, t), (R2, -t) with |t| = 1, as cam2_from_cam1 poses.
std::array<Rigid3d, 4> DecomposeEssential(const Eigen::Matrix3d& E);

// Squared Sampson-like angular error (radians^2) of bearings b1, b2 under E:
//   (b2^T E b1)^2 / (|E b1|^2 + |E^T b2|^2),
// the first-order squared angular perturbation of the two rays that satisfies the epipolar
// constraint (exact distance to the epipolar plane in the limit of one perturbed ray).
double SquaredSampsonAngularError(const Eigen::Matrix3d& E, const Eigen::Vector3d& b1, const Eigen::Vector3d& b2);

// Depths (lambda1, lambda2) along b1 (cam1) and b2 (cam2) of the mid-point of the two rays, or
// nullopt if the rays are parallel (|sin(angle)| < 1e-12).
std::optional<Eigen::Vector2d> MidpointDepths(const Rigid3d& cam2_from_cam1, const Eigen::Vector3d& b1,
                                              const Eigen::Vector3d& b2);

// Picks among DecomposeEssential(E) the pose with the most correspondences (of `indices`) in
// front of both cameras (cheirality, positive mid-point depths). Returns nullopt if no pose has
// at least `min_in_front` such correspondences. *num_in_front (optional) receives the count.
std::optional<Rigid3d> PoseFromEssential(const Eigen::Matrix3d& E, const std::vector<Eigen::Vector3d>& bearings1,
                                         const std::vector<Eigen::Vector3d>& bearings2,
                                         const std::vector<size_t>& indices, size_t min_in_front,
                                         size_t* num_in_front = nullptr);

// Linear eight-point essential matrix (>= 8 indices; Longuet-Higgins 1981, Hartley 1997) on unit
// bearings: the E minimising sum_i (b2_i^T E b1_i)^2 over |E| = 1, projected onto the essential
// manifold (singular values 1, 1, 0), unit Frobenius norm, b2^T E b1 = 0. The N x 9 system is
// reduced by a Householder QR to its 9 x 9 triangle before the SVD (same right singular vectors
// as the SVD of the full system), so the cost is O(N) time and memory; nullopt if not finite.
std::optional<Eigen::Matrix3d> EightPointEssential(const std::vector<Eigen::Vector3d>& bearings1,
                                                   const std::vector<Eigen::Vector3d>& bearings2,
                                                   const std::vector<size_t>& indices);

}  // namespace psfm
