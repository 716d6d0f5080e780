#include "geometry/geodesy.h"

#include <cmath>

#include <Eigen/Geometry>

namespace psfm {
namespace {

constexpr double kWgs84A = 6378137.0;                 // semi-major axis, m
constexpr double kWgs84F = 1.0 / 298.257223563;       // flattening
constexpr double kWgs84E2 = kWgs84F * (2 - kWgs84F);  // first eccentricity squared
constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

}  // namespace

Eigen::Vector3d Wgs84ToEcef(const Eigen::Vector3d& lat_lon_alt) {
  const double lat = lat_lon_alt.x() * kDegToRad, lon = lat_lon_alt.y() * kDegToRad, h = lat_lon_alt.z();
  const double s = std::sin(lat), c = std::cos(lat);
  const double n = kWgs84A / std::sqrt(1 - kWgs84E2 * s * s);  // prime vertical radius of curvature
  return {(n + h) * c * std::cos(lon), (n + h) * c * std::sin(lon), (n * (1 - kWgs84E2) + h) * s};
}

Eigen::Vector3d Wgs84ToEnu(const Eigen::Vector3d& lat_lon_alt, const Eigen::Vector3d& reference) {
  const double lat = reference.x() * kDegToRad, lon = reference.y() * kDegToRad;
  const double sp = std::sin(lat), cp = std::cos(lat), sl = std::sin(lon), cl = std::cos(lon);
  Eigen::Matrix3d enu_from_ecef;
  enu_from_ecef << -sl, cl, 0,  //
      -sp * cl, -sp * sl, cp,   //
      cp * cl, cp * sl, sp;
  return enu_from_ecef * (Wgs84ToEcef(lat_lon_alt) - Wgs84ToEcef(reference));
}

std::vector<Eigen::Vector3d> Wgs84ToEnuAtMean(const std::vector<Eigen::Vector3d>& lat_lon_alt) {
  std::vector<Eigen::Vector3d> enu;
  if (lat_lon_alt.empty()) return enu;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : lat_lon_alt) mean += p;
  mean /= static_cast<double>(lat_lon_alt.size());
  enu.reserve(lat_lon_alt.size());
  for (const auto& p : lat_lon_alt) enu.push_back(Wgs84ToEnu(p, mean));
  return enu;
}

}  // namespace psfm
