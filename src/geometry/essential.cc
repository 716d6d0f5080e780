#include "geometry/essential.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/QR>
#include <Eigen/SVD>

#include "core/check.h"

namespace psfm {

Eigen::Matrix3d CrossMatrix(const Eigen::Vector3d& a) {
  Eigen::Matrix3d m;
  m << 0, -a.z(), a.y(), a.z(), 0, -a.x(), -a.y(), a.x(), 0;
  return m;
}

Eigen::Matrix3d EssentialFromPose(const Rigid3d& cam2_from_cam1) {
  return CrossMatrix(cam2_from_cam1.translation) * cam2_from_cam1.rotation.toRotationMatrix();
}

std::array<Rigid3d, 4> DecomposeEssential(const Eigen::Matrix3d& E) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(E, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d U = svd.matrixU();
  Eigen::Matrix3d V = svd.matrixV();
  if (U.determinant() < 0) U = -U;  // E is defined up to sign: flip to proper rotations
  if (V.determinant() < 0) V = -V;
  Eigen::Matrix3d W;
  W << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  const Eigen::Matrix3d R1 = U * W * V.transpose();
  const Eigen::Matrix3d R2 = U * W.transpose() * V.transpose();
  const Eigen::Vector3d t = U.col(2).normalized();
  std::array<Rigid3d, 4> poses;
  const Eigen::Matrix3d rotations[2] = {R1, R2};
  for (int i = 0; i < 4; ++i) {
    poses[i].rotation = Eigen::Quaterniond(rotations[i / 2]).normalized();
    poses[i].translation = (i % 2 == 0) ? t : Eigen::Vector3d(-t);
  }
  return poses;
}

double SquaredSampsonAngularError(const Eigen::Matrix3d& E, const Eigen::Vector3d& b1, const Eigen::Vector3d& b2) {
  const Eigen::Vector3d Eb1 = E * b1;
  const Eigen::Vector3d Etb2 = E.transpose() * b2;
  const double e = b2.dot(Eb1);
  const double denom = Eb1.squaredNorm() + Etb2.squaredNorm();
  if (!(denom > 0)) return std::numeric_limits<double>::infinity();
  return e * e / denom;
}

std::optional<Eigen::Vector2d> MidpointDepths(const Rigid3d& cam2_from_cam1, const Eigen::Vector3d& b1,
                                              const Eigen::Vector3d& b2) {
  // In cam1: lambda1 b1 = C2 + lambda2 d2 with d2 = R^T b2, C2 = -R^T t (least squares).
  const Eigen::Vector3d d2 = cam2_from_cam1.rotation.inverse() * b2;
  const Eigen::Vector3d c2 = ProjectionCenter(cam2_from_cam1);
  const double a = b1.dot(b1), b = b1.dot(d2), c = d2.dot(d2);
  const double det = a * c - b * b;
  if (!(std::abs(det) > 1e-24 * a * c)) return std::nullopt;
  const double r1 = b1.dot(c2), r2 = d2.dot(c2);
  // Normal equations of min |lambda1 b1 - lambda2 d2 - c2|^2.
  const double lambda1 = (c * r1 - b * r2) / det;
  const double lambda2 = (b * r1 - a * r2) / det;
  return Eigen::Vector2d(lambda1, lambda2);
}

std::optional<Rigid3d> PoseFromEssential(const Eigen::Matrix3d& E, const std::vector<Eigen::Vector3d>& bearings1,
                                         const std::vector<Eigen::Vector3d>& bearings2,
                                         const std::vector<size_t>& indices, size_t min_in_front,
                                         size_t* num_in_front) {
  const std::array<Rigid3d, 4> candidates = DecomposeEssential(E);
  size_t best_count = 0;
  int best = -1;
  for (int k = 0; k < 4; ++k) {
    size_t count = 0;
    for (size_t i : indices) {
      const auto depths = MidpointDepths(candidates[k], bearings1[i], bearings2[i]);
      if (depths && (*depths)(0) > 0 && (*depths)(1) > 0) ++count;
    }
    if (count > best_count) {
      best_count = count;
      best = k;
    }
  }
  if (num_in_front) *num_in_front = best_count;
  if (best < 0 || best_count < min_in_front) return std::nullopt;
  return candidates[best];
}

std::optional<Eigen::Matrix3d> EightPointEssential(const std::vector<Eigen::Vector3d>& bearings1,
                                                   const std::vector<Eigen::Vector3d>& bearings2,
                                                   const std::vector<size_t>& indices) {
  PSFM_CHECK(indices.size() >= 8);
  PSFM_CHECK(bearings1.size() == bearings2.size());
  // Row i: b2 (x) b1, so that row . vec_rowmajor(E) = b2^T E b1. At least 9 rows (a zero row
  // pads the 8-point case) so that R below is square.
  const Eigen::Index rows = std::max<Eigen::Index>(9, static_cast<Eigen::Index>(indices.size()));
  Eigen::Matrix<double, Eigen::Dynamic, 9> A = Eigen::Matrix<double, Eigen::Dynamic, 9>::Zero(rows, 9);
  for (size_t r = 0; r < indices.size(); ++r) {
    PSFM_CHECK(indices[r] < bearings1.size());
    const Eigen::Vector3d& b1 = bearings1[indices[r]];
    const Eigen::Vector3d& b2 = bearings2[indices[r]];
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) A(static_cast<Eigen::Index>(r), 3 * i + j) = b2[i] * b1[j];
  }
  if (!A.allFinite()) return std::nullopt;
  const Eigen::HouseholderQR<Eigen::Ref<Eigen::Matrix<double, Eigen::Dynamic, 9>>> qr(A);  // in place
  const Eigen::Matrix<double, 9, 9> R = A.topRows<9>().triangularView<Eigen::Upper>();
  const Eigen::JacobiSVD<Eigen::Matrix<double, 9, 9>> system(R, Eigen::ComputeFullV);
  const Eigen::Matrix<double, 9, 1> e = system.matrixV().col(8);
  Eigen::Matrix3d E_linear;
  E_linear << e[0], e[1], e[2], e[3], e[4], e[5], e[6], e[7], e[8];
  if (!E_linear.allFinite() || !(E_linear.norm() > 0)) return std::nullopt;
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(E_linear, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d E = svd.matrixU() * Eigen::Vector3d(1, 1, 0).asDiagonal() * svd.matrixV().transpose();
  if (!E.allFinite() || !(E.norm() > 0)) return std::nullopt;
  return Eigen::Matrix3d(E / E.norm());
}

}  // namespace psfm
