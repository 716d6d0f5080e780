// COLMAP 3.8 sparse model I/O: cameras / images / points3D in text (*.txt) or binary (*.bin)
// form, byte-for-byte the layouts of COLMAP's reconstruction.cc, so psfm models open in COLMAP's
// GUI and in downstream dense tools (OpenMVS, COLMAP MVS), and COLMAP models load in psfm.
//
//   cameras.txt   CAMERA_ID MODEL WIDTH HEIGHT PARAMS[]
//   images.txt    IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME, then one line of X Y POINT3D_ID
//                 triples (POINT3D_ID = -1 when the keypoint observes no point)
//   points3D.txt  POINT3D_ID X Y Z R G B ERROR (IMAGE_ID POINT2D_IDX)...
//   *.bin         little-endian: counts uint64, ids uint32 (point ids uint64), doubles, names
//                 NUL-terminated (COLMAP's WriteBinary layouts).
// Cameras are converted with CameraToColmap / CameraFromColmap (geometry/camera.h): exact for
// PINHOLE, OPENCV, FULL_OPENCV and the simpler models; others raise InputError. Pixel
// coordinates are written as stored (no 0.5 shift; see geometry/camera.h).
//
// Only registered images are written (as COLMAP does); track elements of unregistered images are
// dropped on writing. Images read from a model are registered. Text doubles use %.17g, so text
// and binary round trips are exact.
#pragma once

#include <istream>
#include <string>

#include "scene/scene.h"

namespace psfm {

enum class ColmapFormat { kText, kBinary, kBoth };

// Reads a model from `dir`: binary if cameras.bin exists there, else text. Throws InputError
// naming the file and line (text) or record (binary) for missing, malformed or inconsistent files.
Reconstruction ReadColmapModel(const std::string& dir);
Reconstruction ReadColmapModelText(const std::string& dir);
Reconstruction ReadColmapModelBinary(const std::string& dir);
// The same readers on the files' contents (streams for text, bytes for binary); `dir` names the
// files in messages. ReadColmapModelText / Binary open the files and call these.
Reconstruction ParseColmapModelText(std::istream& cameras, std::istream& images, std::istream& points,
                                    const std::string& dir);
Reconstruction ParseColmapModelBinary(const std::string& cameras, const std::string& images,
                                      const std::string& points, const std::string& dir);

// Writes the model into `dir` (created if missing). Files are first written to a temporary
// directory inside `dir` and then renamed into place, so readers never see half-written files.
// Throws InputError if the directory cannot be written, or (text) an image name has whitespace.
void WriteColmapModel(const Reconstruction& rec, const std::string& dir, ColmapFormat format = ColmapFormat::kBinary);

}  // namespace psfm
