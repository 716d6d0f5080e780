#include "geometry/similarity.h"

#include <cmath>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include "core/check.h"

namespace psfm {
namespace {

// True when the points are not (nearly) collinear: the second eigenvalue of their scatter
// matrix is not negligible against the first.
bool NonCollinear(const std::vector<Eigen::Vector3d>& points, const std::vector<size_t>* indices) {
  const size_t n = indices ? indices->size() : points.size();
  if (n < 3) return false;
  auto at = [&](size_t k) -> const Eigen::Vector3d& { return points[indices ? (*indices)[k] : k]; };
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (size_t k = 0; k < n; ++k) mean += at(k);
  mean /= static_cast<double>(n);
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (size_t k = 0; k < n; ++k) scatter += (at(k) - mean) * (at(k) - mean).transpose();
  const Eigen::Vector3d eig = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(scatter).eigenvalues();  // ascending
  return eig(2) > 0 && eig(1) > 1e-10 * eig(2);
}

// Umeyama (1991) least-squares similarity, the minimizer of the MSE e^2 of paper Eq. 7.
std::optional<Sim3d> UmeyamaOnIndices(const std::vector<Eigen::Vector3d>& src, const std::vector<Eigen::Vector3d>& dst,
                                      const std::vector<size_t>* indices) {
  if (!NonCollinear(src, indices) || !NonCollinear(dst, indices)) return std::nullopt;
  const size_t n = indices ? indices->size() : src.size();
  Eigen::Matrix3Xd a(3, n), b(3, n);
  for (size_t k = 0; k < n; ++k) {
    const size_t i = indices ? (*indices)[k] : k;
    a.col(k) = src[i];
    b.col(k) = dst[i];
  }
  const Eigen::Matrix4d T = Eigen::umeyama(a, b, true);
  if (!T.allFinite()) return std::nullopt;
  const Eigen::Matrix3d sR = T.topLeftCorner<3, 3>();
  const double scale = std::cbrt(sR.determinant());
  if (!(scale > 0) || !std::isfinite(scale)) return std::nullopt;
  Sim3d sim;
  sim.scale = scale;
  sim.rotation = Eigen::Quaterniond(sR / scale).normalized();
  sim.translation = T.topRightCorner<3, 1>();
  return sim;
}

// RANSAC estimator over 3-point samples, Umeyama on any sample size.
struct SimilarityEstimator {
  using Model = Sim3d;
  static constexpr size_t kMinNumSamples = 3;
  const std::vector<Eigen::Vector3d>& src;
  const std::vector<Eigen::Vector3d>& dst;
  const SimilarityResidual& residual;

  size_t NumData() const { return src.size(); }
  std::vector<Model> Estimate(const std::vector<size_t>& sample) const {
    if (auto sim = UmeyamaOnIndices(src, dst, &sample)) return {*sim};
    return {};
  }
  void Residuals(const Model& model, std::vector<double>* squared_residuals) const {
    squared_residuals->resize(src.size());
    for (size_t i = 0; i < src.size(); ++i) (*squared_residuals)[i] = residual(model, i);
  }
};

}  // namespace

std::optional<Sim3d> EstimateSim3d(const std::vector<Eigen::Vector3d>& src, const std::vector<Eigen::Vector3d>& dst) {
  if (src.size() != dst.size()) return std::nullopt;
  return UmeyamaOnIndices(src, dst, nullptr);
}

SimilarityResidual PointDistanceResidual(const std::vector<Eigen::Vector3d>& src,
                                         const std::vector<Eigen::Vector3d>& dst) {
  // Captured by reference: the vectors must outlive the returned function.
  return [&src, &dst](const Sim3d& dst_from_src, size_t i) { return (dst[i] - dst_from_src * src[i]).squaredNorm(); };
}

RansacReport<Sim3d> EstimateSim3dRansac(const std::vector<Eigen::Vector3d>& src,
                                        const std::vector<Eigen::Vector3d>& dst, const RansacOptions& options,
                                        SimilarityResidual residual) {
  if (src.size() != dst.size()) throw InputError("EstimateSim3dRansac: src and dst differ in size");
  if (!residual) residual = PointDistanceResidual(src, dst);
  const SimilarityEstimator estimator{src, dst, residual};
  return Ransac(options, estimator);
}

}  // namespace psfm
