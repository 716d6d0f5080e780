// The non-linear refinement step shared by the pose estimators (absolute_pose.cc,
// relative_pose.cc): a small Ceres problem on one rotation (quaternion) and one translation.
#pragma once

#include <ceres/ceres.h>

#include "geometry/rigid.h"

namespace psfm {

// Solves `problem` (a few hundred residuals on a pose) with dense QR, at most 50 iterations,
// one thread, silently. Returns whether Ceres reports the solution usable.
bool SolveSmallPoseProblem(ceres::Problem* problem);

// The solved pose (q normalized; t normalized too with unit_translation, for a relative pose
// known up to scale), or `initial` when q or t is not finite after the solve.
Rigid3d RefinedOrInitial(const Eigen::Quaterniond& q, const Eigen::Vector3d& t, bool unit_translation,
                         const Rigid3d& initial);

}  // namespace psfm
