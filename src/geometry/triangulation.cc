#include "geometry/triangulation.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/SVD>

#include "core/check.h"

namespace psfm {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Linear triangulation (Hartley & Zisserman 12.2): for each view P = [R | t], the rows
// x P3 - P1 and y P3 - P2 of A, and X = the right singular vector of the smallest singular
// value. Returns nullopt for a point at infinity (parallel rays).
std::optional<Eigen::Vector3d> TriangulateDlt(const std::vector<Eigen::Matrix<double, 3, 4>>& P,
                                              const std::vector<Eigen::Vector2d>& x) {
  Eigen::MatrixXd A(2 * P.size(), 4);
  for (size_t i = 0; i < P.size(); ++i) {
    A.row(2 * i) = x[i].x() * P[i].row(2) - P[i].row(0);
    A.row(2 * i + 1) = x[i].y() * P[i].row(2) - P[i].row(1);
  }
  // Row scaling does not change the solution but keeps the SVD well conditioned.
  for (Eigen::Index r = 0; r < A.rows(); ++r) {
    const double n = A.row(r).norm();
    if (n > 0) A.row(r) /= n;
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  const Eigen::Vector4d X = svd.matrixV().col(3);
  if (!(std::abs(X(3)) > 1e-12 * X.head<3>().norm())) return std::nullopt;
  return Eigen::Vector3d(X.head<3>() / X(3));
}

// Gauss–Newton on the normalized reprojection error sum_i |pi(R_i X + t_i) - x_i|^2 with the
// analytic Jacobian of the pinhole projection. Stops when a step does not lower the cost.
Eigen::Vector3d RefineGaussNewton(const std::vector<Eigen::Matrix<double, 3, 4>>& P,
                                  const std::vector<Eigen::Vector2d>& x, Eigen::Vector3d X) {
  auto cost_of = [&](const Eigen::Vector3d& point) {
    double c = 0;
    for (size_t i = 0; i < P.size(); ++i) {
      const Eigen::Vector3d p = P[i].leftCols<3>() * point + P[i].col(3);
      c += (p.head<2>() / p.z() - x[i]).squaredNorm();
    }
    return c;
  };
  double cost = cost_of(X);
  for (int iter = 0; iter < 10; ++iter) {
    Eigen::Matrix3d JtJ = Eigen::Matrix3d::Zero();
    Eigen::Vector3d Jtr = Eigen::Vector3d::Zero();
    for (size_t i = 0; i < P.size(); ++i) {
      const Eigen::Vector3d p = P[i].leftCols<3>() * X + P[i].col(3);
      if (!(p.z() > 0)) return X;
      const double iz = 1.0 / p.z();
      const Eigen::Vector2d r = p.head<2>() * iz - x[i];
      Eigen::Matrix<double, 2, 3> dproj;
      dproj << iz, 0, -p.x() * iz * iz, 0, iz, -p.y() * iz * iz;
      const Eigen::Matrix<double, 2, 3> J = dproj * P[i].leftCols<3>();
      JtJ += J.transpose() * J;
      Jtr += J.transpose() * r;
    }
    const Eigen::Vector3d step = JtJ.ldlt().solve(-Jtr);
    if (!step.allFinite()) return X;
    const Eigen::Vector3d candidate = X + step;
    const double new_cost = cost_of(candidate);
    if (!(new_cost < cost)) return X;
    X = candidate;
    const bool converged = cost - new_cost < 1e-14 * (1 + cost);
    cost = new_cost;
    if (converged) break;
  }
  return X;
}

}  // namespace

void TriangulationOptions::Check() const {
  if (!(min_angle_deg >= 0 && min_angle_deg < 180))
    throw InputError("TriangulationOptions.min_angle_deg must be in [0, 180)");
  if (!(max_error_normalized >= 0)) throw InputError("TriangulationOptions.max_error_normalized must be >= 0");
}

double TriangulationAngleDeg(const Eigen::Vector3d& center1, const Eigen::Vector3d& center2,
                             const Eigen::Vector3d& point) {
  const Eigen::Vector3d ray1 = point - center1;
  const Eigen::Vector3d ray2 = point - center2;
  return std::atan2(ray1.cross(ray2).norm(), ray1.dot(ray2)) * 180.0 / kPi;
}

std::optional<Eigen::Vector3d> TriangulatePoint(const std::vector<Rigid3d>& cams_from_world,
                                                const std::vector<Eigen::Vector2d>& points_normalized,
                                                const TriangulationOptions& options) {
  options.Check();
  if (cams_from_world.size() != points_normalized.size())
    throw InputError("TriangulatePoint: cams_from_world and points_normalized differ in size");
  if (cams_from_world.size() < 2) return std::nullopt;
  std::vector<Eigen::Matrix<double, 3, 4>> P;
  P.reserve(cams_from_world.size());
  for (const Rigid3d& pose : cams_from_world) P.push_back(pose.ToMatrix());

  std::optional<Eigen::Vector3d> X = TriangulateDlt(P, points_normalized);
  if (!X || !X->allFinite()) return std::nullopt;
  if (options.refine) X = RefineGaussNewton(P, points_normalized, *X);

  // Cheirality and reprojection checks in every view.
  for (size_t i = 0; i < P.size(); ++i) {
    const Eigen::Vector3d p = P[i].leftCols<3>() * *X + P[i].col(3);
    if (!(p.z() > 0)) return std::nullopt;
    if (options.max_error_normalized > 0 &&
        !((p.head<2>() / p.z() - points_normalized[i]).norm() <= options.max_error_normalized))
      return std::nullopt;
  }
  // Largest pairwise triangulation angle.
  double max_angle_deg = 0;
  for (size_t i = 0; i < P.size(); ++i)
    for (size_t j = i + 1; j < P.size(); ++j)
      max_angle_deg = std::max(max_angle_deg, TriangulationAngleDeg(ProjectionCenter(cams_from_world[i]),
                                                                    ProjectionCenter(cams_from_world[j]), *X));
  if (max_angle_deg < options.min_angle_deg) return std::nullopt;
  return X;
}

}  // namespace psfm
