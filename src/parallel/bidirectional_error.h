// Bidirectional reprojection error of a similarity between two models (paper Eq. 8), the
// inlier test of the merging RANSAC. For a common point pair (s_i, r_i) and T = ref_from_source:
//   r_i^2 = 1/(m + l) * ( sum_{j=1..m} |P(C_j, T s_i)    - x_ij|^2     m reference images observing r_i
//                       + sum_{j=1..l} |P(C_j, T^-1 r_i) - x_ij|^2 )   l source images observing s_i
// in squared pixels; P projects with the Brown camera of each image.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "geometry/similarity.h"
#include "parallel/common_points.h"
#include "scene/scene.h"

namespace psfm {

class BidirectionalReprojectionError {
 public:
  // Gathers the observations of each pair; the models need not outlive this object.
  BidirectionalReprojectionError(const Reconstruction& source, const Reconstruction& reference,
                                 const std::vector<CommonPoint>& common);

  size_t size() const { return pairs_.size(); }
  // r_i^2 of Eq. 8 in px^2; kBehindPenalty when a point falls behind one of the cameras.
  double SquaredError(const Sim3d& ref_from_source, size_t i) const;
  // The residual for EstimateSim3dRansac (copies this object's data).
  SimilarityResidual AsResidual() const;

  // Source and reference point positions of every pair (the Umeyama data of Eq. 7).
  const std::vector<Eigen::Vector3d>& source_points() const { return source_xyz_; }
  const std::vector<Eigen::Vector3d>& reference_points() const { return reference_xyz_; }

  static constexpr double kBehindPenalty = 1e12;  // px^2

 private:
  struct View {
    Rigid3d cam_from_world;
    size_t camera_index = 0;  // into cameras_
    Eigen::Vector2d observed;
  };
  struct PairViews {
    std::vector<View> reference_views;  // views of r_i (reference frame)
    std::vector<View> source_views;     // views of s_i (source frame)
  };
  // Sum of squared pixel errors of xyz in the views; false if behind a camera.
  bool SumSquared(const std::vector<View>& views, const Eigen::Vector3d& xyz, double* sum) const;
  void AddViews(const Reconstruction& rec, const Point3D& point, std::vector<View>* views);

  std::vector<Camera> cameras_;  // cameras of both models
  std::vector<PairViews> pairs_;
  std::vector<Eigen::Vector3d> source_xyz_, reference_xyz_;
};

}  // namespace psfm
