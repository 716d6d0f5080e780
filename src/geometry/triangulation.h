// Multi-view triangulation: linear DLT on normalized coordinates, then Gauss–Newton refinement
// of the reprojection error in normalized units, with cheirality and angle checks.
#pragma once

#include <optional>
#include <vector>

#include <Eigen/Core>

#include "core/fields.h"
#include "geometry/rigid.h"

namespace psfm {

struct TriangulationOptions {
  double min_angle_deg = 1.5;       // reject if the largest pairwise ray angle is below this
  double max_error_normalized = 0;  // reject if any view's reprojection error (normalized units) exceeds this; 0: no check
  bool refine = true;               // non-linear refinement after DLT

  // Throws InputError naming the bad field (min_angle_deg in [0, 180), max_error_normalized >= 0).
  void Check() const;
};

// The field list (core/fields.h).
PSFM_VISIT_FIELDS(TriangulationOptions) {
  PSFM_FIELD(min_angle_deg);
  PSFM_FIELD(max_error_normalized);
  PSFM_FIELD(refine);
}

// cams_from_world[i] and points_normalized[i] (undistorted, z = 1) are one view. Returns the
// world point if it lies in front of every camera and passes the options' checks.
std::optional<Eigen::Vector3d> TriangulatePoint(const std::vector<Rigid3d>& cams_from_world,
                                                const std::vector<Eigen::Vector2d>& points_normalized,
                                                const TriangulationOptions& options);

// Angle in degrees between the rays from two camera centres to a point.
double TriangulationAngleDeg(const Eigen::Vector3d& center1, const Eigen::Vector3d& center2,
                             const Eigen::Vector3d& point);

}  // namespace psfm
