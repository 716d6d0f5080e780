// PLY point clouds (xyz + rgb) for viewers and dense tools: binary little-endian (default) or
// ASCII, one "vertex" element with double x, y, z and uchar red, green, blue.
#pragma once

#include <istream>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "scene/scene.h"

namespace psfm {

enum class PlyFormat { kBinaryLittleEndian, kAscii };

struct PlyPoint {
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero();  // world coordinates
  Eigen::Matrix<uint8_t, 3, 1> rgb = Eigen::Matrix<uint8_t, 3, 1>::Zero();
};

// Writes the points; throws InputError naming the path if it cannot be written.
void WritePly(const std::vector<PlyPoint>& points, const std::string& path,
              PlyFormat format = PlyFormat::kBinaryLittleEndian);
// Writes the 3D points of a reconstruction (in increasing point id order) with their colours.
void WritePly(const Reconstruction& rec, const std::string& path, PlyFormat format = PlyFormat::kBinaryLittleEndian);

// Reads a PLY point cloud with a vertex element holding x, y, z (float or double) and optionally
// red, green, blue (uchar); other vertex properties of scalar type are skipped, later elements are
// ignored. Throws InputError naming the file (and line for ASCII) on malformed input.
std::vector<PlyPoint> ReadPly(const std::string& path);
// Same, for the content of a PLY file (opened in binary mode); `source` names it in messages.
std::vector<PlyPoint> ParsePly(std::istream& in, const std::string& source);

}  // namespace psfm
