// Ground control points: OpenDroneMap's gcp_list.txt and a control-point name list.
//
// gcp_list.txt (https://docs.opendronemap.org/gcp/):
//   line 1:  the coordinate system: "EPSG:32632", "WGS84 UTM 32N" or a PROJ string
//   then:    geo_x geo_y geo_z im_x im_y image_name [gcp_name] [extra fields ignored]
// One line per image observation. Lines without a gcp_name are grouped by identical
// coordinates and named gcp_1, gcp_2, ... in order of first appearance. Blank lines and lines
// starting with '#' are skipped. Image coordinates are pixels (OpenCV convention, as psfm's
// keypoints). The CRS text is kept verbatim; coordinates.h interprets it.
#pragma once

#include <istream>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace psfm {

struct GcpObservation {
  std::string image_name;                        // as written in the file (name or basename)
  Eigen::Vector2d xy = Eigen::Vector2d::Zero();  // pixels
  int line = 0;                                  // 1-based line in the source file
};

struct GroundControlPoint {
  std::string name;
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero();  // surveyed coordinates in the file's CRS
  std::vector<GcpObservation> observations;
};

struct GcpList {
  std::string crs;                         // first line of the file, trimmed
  std::vector<GroundControlPoint> points;  // in order of first appearance
  std::string source;                      // file name, for messages

  // Index of the point with this name, or -1.
  int Find(const std::string& name) const;
};

// Parses gcp_list.txt content; `source` names the input in messages. Throws InputError naming
// source and line for a missing CRS line, a malformed line (too few fields, a non-numeric or
// non-finite coordinate) or a named point whose coordinates differ between lines.
GcpList ParseGcpList(std::istream& in, const std::string& source);
// Reads a gcp_list.txt file (InputError if it cannot be opened).
GcpList ReadGcpList(const std::string& path);
// Writes the list in the same format (every line named; %.4f geo, %.3f image coordinates).
void WriteGcpList(const GcpList& gcps, const std::string& path);

// Reads a control-point list: one GCP name per line, '#' comments and blank lines skipped,
// surrounding whitespace trimmed, duplicates dropped (first occurrence kept).
std::vector<std::string> ParseControlList(std::istream& in, const std::string& source);
std::vector<std::string> ReadControlList(const std::string& path);

}  // namespace psfm
