// Coordinate systems (the PROJ adapter; the rest of psfm sees only these types).
// Geo-referencing works in a local metric frame: local = crs - offset, where the CRS is a
// projected (metric) system and the offset a rounded mean of the data, so that doubles keep
// sub-millimetre precision with UTM-sized coordinates. Heights pass through unchanged
// (ellipsoidal heights stay ellipsoidal; no geoid grids are used).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace psfm {

// Canonical PROJ definition of a CRS header as OpenDroneMap writes it: "WGS84 UTM 32N" ->
// "EPSG:32632" (S -> EPSG:327zz); anything else (EPSG:xxxx, +proj=... strings, WKT) is returned
// trimmed. Throws InputError for a malformed "WGS84 UTM" header (zone outside 1..60, no N/S).
std::string NormalizeCrsDefinition(const std::string& text);

// "EPSG:326zz" / "EPSG:327zz": the WGS84 UTM zone containing (lon, lat) in degrees.
std::string UtmCrsForLonLat(double lon_deg, double lat_deg);

// Transforms between WGS84 and one CRS. Axis order is normalised: geographic coordinates are
// (longitude deg, latitude deg, height m) on the CRS side; projected ones (easting, northing,
// height). Not thread-safe (one PROJ context per object); create one per thread.
class CrsTransformer {
 public:
  // Throws InputError naming the definition when PROJ does not know the CRS, or when it is
  // neither projected nor geographic.
  explicit CrsTransformer(const std::string& crs_definition);
  ~CrsTransformer();
  CrsTransformer(const CrsTransformer&) = delete;
  CrsTransformer& operator=(const CrsTransformer&) = delete;

  const std::string& definition() const;
  bool IsGeographic() const;  // lon/lat degrees (e.g. EPSG:4326) rather than metres
  // WGS84 (latitude deg, longitude deg, ellipsoidal height m) -> CRS coordinates.
  Eigen::Vector3d FromWgs84(const Eigen::Vector3d& lat_lon_alt) const;
  // CRS coordinates -> WGS84 (latitude deg, longitude deg, height m).
  Eigen::Vector3d ToWgs84(const Eigen::Vector3d& crs_xyz) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// A local metric frame: local = crs - offset (metres).
struct LocalFrame {
  std::string crs;                                   // PROJ definition of the metric CRS
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  // CRS coordinates of the local origin, m

  Eigen::Vector3d ToLocal(const Eigen::Vector3d& crs_xyz) const { return crs_xyz - offset; }
  Eigen::Vector3d ToCrs(const Eigen::Vector3d& local_xyz) const { return local_xyz + offset; }
};

// Offset for a local frame: the mean of the points with x and y rounded to a multiple of
// round_m (metres) and z = 0 (heights are small numbers already). Zero for no points.
Eigen::Vector3d RoundedMeanOffset(const std::vector<Eigen::Vector3d>& crs_points, double round_m = 100.0);

// Converts WGS84 (lat, lon, alt) positions to a local metric frame. The CRS is crs_definition
// when not empty (must be projected: InputError otherwise), else the UTM zone of the mean
// position; the offset is RoundedMeanOffset of the converted points. `frame` receives the
// frame; the return value is the positions in it.
std::vector<Eigen::Vector3d> Wgs84ToLocalFrame(const std::vector<Eigen::Vector3d>& lat_lon_alt,
                                               const std::string& crs_definition, LocalFrame* frame);

}  // namespace psfm
