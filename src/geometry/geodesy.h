// WGS84 geodesy as pure kernels: geodetic (latitude, longitude, ellipsoidal height) to
// Earth-centred Earth-fixed (ECEF) and to a local east-north-up (ENU) tangent frame. Used where
// only relative metric positions are needed (GPS neighbours for pair selection); projected
// frames for outputs go through PROJ (mapper/coordinates.h).
#pragma once

#include <vector>

#include <Eigen/Core>

namespace psfm {

// WGS84 (latitude deg, longitude deg, ellipsoidal height m) -> ECEF (m).
Eigen::Vector3d Wgs84ToEcef(const Eigen::Vector3d& lat_lon_alt);

// ENU (m) of `lat_lon_alt` in the tangent frame at `reference` (both WGS84 lat, lon, alt):
// x east, y north, z up, origin at the reference.
Eigen::Vector3d Wgs84ToEnu(const Eigen::Vector3d& lat_lon_alt, const Eigen::Vector3d& reference);

// ENU of every position in the frame at their mean latitude / longitude / height (an empty
// input gives an empty output). Positions must be finite.
std::vector<Eigen::Vector3d> Wgs84ToEnuAtMean(const std::vector<Eigen::Vector3d>& lat_lon_alt);

}  // namespace psfm
