// Convex hull (Andrew's monotone chain) and polygon area, used by the match-graph overlap term
// (paper Eq. 4: w_overlap = (CH_i + CH_j) / (A_i + A_j)).
#pragma once

#include <vector>

#include <Eigen/Core>

namespace psfm {

// Counter-clockwise hull without collinear points, starting at the lowest-x (then lowest-y)
// point. Fewer than 3 non-collinear points give the degenerate hull (0, 1 or 2 points).
std::vector<Eigen::Vector2d> ConvexHull(std::vector<Eigen::Vector2d> points);
// Absolute area of a simple polygon (shoelace formula); 0 for fewer than 3 vertices.
double PolygonArea(const std::vector<Eigen::Vector2d>& polygon);

}  // namespace psfm
