// Rigid and similarity transforms. Conventions: x_cam = R * x_world + t ("cam_from_world"),
// quaternion (w, x, y, z) as in COLMAP's images.txt.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace psfm {

struct Rigid3d {
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  Eigen::Vector3d operator*(const Eigen::Vector3d& x) const { return rotation * x + translation; }
  Rigid3d Inverse() const {
    Rigid3d inv;
    inv.rotation = rotation.inverse();
    inv.translation = -(inv.rotation * translation);
    return inv;
  }
  Eigen::Matrix<double, 3, 4> ToMatrix() const {
    Eigen::Matrix<double, 3, 4> m;
    m.leftCols<3>() = rotation.toRotationMatrix();
    m.col(3) = translation;
    return m;
  }
};

inline Rigid3d operator*(const Rigid3d& a, const Rigid3d& b) {
  Rigid3d c;
  c.rotation = (a.rotation * b.rotation).normalized();
  c.translation = a.rotation * b.translation + a.translation;
  return c;
}

// Camera centre in world coordinates of a cam_from_world pose: C = -R^T t.
inline Eigen::Vector3d ProjectionCenter(const Rigid3d& cam_from_world) {
  return -(cam_from_world.rotation.inverse() * cam_from_world.translation);
}

// Similarity x_b = scale * R * x_a + t ("b_from_a").
struct Sim3d {
  double scale = 1.0;
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  Eigen::Vector3d operator*(const Eigen::Vector3d& x) const { return scale * (rotation * x) + translation; }
  Sim3d Inverse() const {
    Sim3d inv;
    inv.scale = 1.0 / scale;
    inv.rotation = rotation.inverse();
    inv.translation = -(inv.scale * (inv.rotation * translation));
    return inv;
  }
  Eigen::Matrix4d ToMatrix() const {
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
    m.topLeftCorner<3, 3>() = scale * rotation.toRotationMatrix();
    m.topRightCorner<3, 1>() = translation;
    return m;
  }
};

// Transforms a camera pose when the world is mapped by new_from_old:
// new cam_from_world = cam_from_old * old_from_new, with the scale absorbed into translation.
inline Rigid3d TransformPose(const Sim3d& new_from_old, const Rigid3d& cam_from_old) {
  Rigid3d out;
  out.rotation = (cam_from_old.rotation * new_from_old.rotation.inverse()).normalized();
  const Eigen::Vector3d center_new = new_from_old * ProjectionCenter(cam_from_old);
  out.translation = -(out.rotation * center_new);
  return out;
}

}  // namespace psfm
