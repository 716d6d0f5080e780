#include "geometry/opengv_adapter.h"

#include <opengv/absolute_pose/CentralAbsoluteAdapter.hpp>
#include <opengv/absolute_pose/methods.hpp>
#include <opengv/relative_pose/CentralRelativeAdapter.hpp>
#include <opengv/relative_pose/methods.hpp>


#include "core/check.h"

namespace psfm {
namespace {

// OpenGV adapters index into the full vectors; copying only the selected entries keeps a
// minimal solve O(sample size) instead of O(number of correspondences).
template <typename VectorList>
VectorList Gather(const std::vector<Eigen::Vector3d>& v, const std::vector<size_t>& indices) {
  VectorList out;
  out.reserve(indices.size());
  for (size_t i : indices) out.push_back(v[i]);
  return out;
}

std::vector<int> Iota(size_t n) {
  std::vector<int> idx(n);
  for (size_t i = 0; i < n; ++i) idx[i] = static_cast<int>(i);
  return idx;
}

Rigid3d FromGvAbsolute(const opengv::transformation_t& world_from_cam) {
  const Eigen::Matrix3d R_cam_from_world = world_from_cam.leftCols<3>().transpose();
  Rigid3d pose;
  pose.rotation = Eigen::Quaterniond(R_cam_from_world).normalized();
  pose.translation = -(R_cam_from_world * world_from_cam.col(3));
  return pose;
}

bool AllFinite(const Eigen::MatrixXd& m) { return m.allFinite(); }

}  // namespace

std::vector<Eigen::Matrix3d> FivePointEssentials(const std::vector<Eigen::Vector3d>& bearings1,
                                                 const std::vector<Eigen::Vector3d>& bearings2,
                                                 const std::vector<size_t>& indices) {
  PSFM_CHECK(indices.size() == 5);
  const auto b1 = Gather<opengv::bearingVectors_t>(bearings1, indices);
  const auto b2 = Gather<opengv::bearingVectors_t>(bearings2, indices);
  opengv::relative_pose::CentralRelativeAdapter adapter(b1, b2);
  const opengv::complexEssentials_t solutions =
      opengv::relative_pose::fivept_stewenius(adapter, Iota(indices.size()));
  std::vector<Eigen::Matrix3d> essentials;
  for (const auto& c : solutions) {
    const Eigen::Matrix3d real = c.real();
    const double norm = real.norm();
    if (!(norm > 0) || !real.allFinite()) continue;
    if (c.imag().norm() > 1e-8 * norm) continue;  // complex root: no real essential matrix
    essentials.push_back(real.transpose() / norm);
  }
  return essentials;
}

std::vector<Rigid3d> P3PKneip(const std::vector<Eigen::Vector3d>& bearings,
                              const std::vector<Eigen::Vector3d>& points_world, const std::vector<size_t>& indices) {
  PSFM_CHECK(indices.size() == 3);
  const auto b = Gather<opengv::bearingVectors_t>(bearings, indices);
  const auto p = Gather<opengv::points_t>(points_world, indices);
  opengv::absolute_pose::CentralAbsoluteAdapter adapter(b, p);
  const opengv::transformations_t solutions = opengv::absolute_pose::p3p_kneip(adapter, Iota(indices.size()));
  std::vector<Rigid3d> poses;
  for (const auto& T : solutions) {
    if (!AllFinite(T)) continue;
    poses.push_back(FromGvAbsolute(T));
  }
  return poses;
}

std::optional<Rigid3d> EPnP(const std::vector<Eigen::Vector3d>& bearings,
                            const std::vector<Eigen::Vector3d>& points_world, const std::vector<size_t>& indices) {
  PSFM_CHECK(indices.size() >= 6);
  const auto b = Gather<opengv::bearingVectors_t>(bearings, indices);
  const auto p = Gather<opengv::points_t>(points_world, indices);
  opengv::absolute_pose::CentralAbsoluteAdapter adapter(b, p);
  const opengv::transformation_t T = opengv::absolute_pose::epnp(adapter, Iota(indices.size()));
  if (!AllFinite(T)) return std::nullopt;
  const Eigen::Matrix3d R = T.leftCols<3>();
  if (std::abs(R.determinant() - 1.0) > 1e-6) return std::nullopt;
  return FromGvAbsolute(T);
}

}  // namespace psfm
