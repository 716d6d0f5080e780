// The one adapter to OpenGV (Kneip & Furgale 2014): minimal and linear solvers on our types.
// Conventions are converted here, so the rest of psfm never sees OpenGV's:
//  - OpenGV essentials satisfy b1^T E_gv b2 = 0 (pose of cam2 in cam1); ours satisfy
//    b2^T E b1 = 0 with E = [t]x R for x_cam2 = R x_cam1 + t (cam2_from_cam1), so E = E_gv^T.
//  - OpenGV absolute poses are [R_world_from_cam | C_world]; we return cam_from_world.
#pragma once

#include <optional>
#include <vector>

#include <Eigen/Core>

#include "geometry/rigid.h"

namespace psfm {

// Five-point essential matrices (Stewenius et al. 2006) from bearings1[i] <-> bearings2[i],
// i in `indices` (exactly 5). Only real solutions; each normalized to unit Frobenius norm and
// satisfying b2^T E b1 = 0.
std::vector<Eigen::Matrix3d> FivePointEssentials(const std::vector<Eigen::Vector3d>& bearings1,
                                                 const std::vector<Eigen::Vector3d>& bearings2,
                                                 const std::vector<size_t>& indices);

// P3P (Kneip et al. 2011) from 3 bearing / world-point pairs: up to 4 cam_from_world poses.
std::vector<Rigid3d> P3PKneip(const std::vector<Eigen::Vector3d>& bearings,
                              const std::vector<Eigen::Vector3d>& points_world, const std::vector<size_t>& indices);

// EPnP (Lepetit et al. 2009) on >= 6 correspondences: the cam_from_world pose, or nullopt if
// the solver returns a non-finite result.
std::optional<Rigid3d> EPnP(const std::vector<Eigen::Vector3d>& bearings,
                            const std::vector<Eigen::Vector3d>& points_world, const std::vector<size_t>& indices);

}  // namespace psfm
