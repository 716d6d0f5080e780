// EXIF metadata of an image file (exiv2 adapter): focal length, focal-plane resolution,
// 35 mm equivalent focal length and GPS position. Only the fields psfm uses.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

#include <Eigen/Core>

namespace psfm {

struct ImageExif {
  std::optional<double> focal_length_mm;           // Exif.Photo.FocalLength
  std::optional<double> focal_length_35mm;         // Exif.Photo.FocalLengthIn35mmFilm, mm
  // Exif.Photo.FocalPlaneXResolution converted to pixels per millimetre (via the unit tag), and
  // the image width it refers to (Exif.Photo.PixelXDimension; 0 when absent).
  std::optional<double> focal_plane_px_per_mm;
  int focal_plane_reference_width_px = 0;
  // GPS: latitude (deg, north positive), longitude (deg, east positive), altitude (m, above
  // sea level positive).
  std::optional<Eigen::Vector3d> gps;
};

// Reads the EXIF block of `path`. Files without EXIF, or that exiv2 cannot parse, give an
// empty ImageExif (never throws; the image reader reports unreadable files itself).
ImageExif ReadImageExif(const std::string& path);
// Same, for an image file's bytes held in memory.
ImageExif ParseImageExif(const uint8_t* data, size_t size);

// Writes the given fields into the file's EXIF block (the others are kept). Returns false if
// the file cannot be opened or written. Used by the synthetic renderer and the tests.
bool WriteImageExif(const std::string& path, const ImageExif& exif);

// Focal length prior in pixels for an image of width x height from EXIF:
//   1) FocalLength (mm) * FocalPlaneXResolution (px/mm), rescaled by width / PixelXDimension
//      when the image was resized after capture;
//   2) else FocalLengthIn35mmFilm / 36 mm * max(width, height).
// std::nullopt when neither is present or the value is not positive and finite.
std::optional<double> FocalLengthPxFromExif(const ImageExif& exif, int width, int height);

}  // namespace psfm
