#include "geometry/pose_refinement.h"

namespace psfm {

bool SolveSmallPoseProblem(ceres::Problem* problem) {
  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::DENSE_QR;
  solver_options.max_num_iterations = 50;
  solver_options.num_threads = 1;
  solver_options.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, problem, &summary);
  return summary.IsSolutionUsable();
}

Rigid3d RefinedOrInitial(const Eigen::Quaterniond& q, const Eigen::Vector3d& t, bool unit_translation,
                         const Rigid3d& initial) {
  if (!q.coeffs().allFinite() || !t.allFinite()) return initial;
  Rigid3d refined;
  refined.rotation = q.normalized();
  refined.translation = unit_translation ? Eigen::Vector3d(t.normalized()) : t;
  return refined;
}

}  // namespace psfm
