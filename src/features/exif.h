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
  std::string make;        // Exif.Image.Make, trimmed ("" when absent)
  std::string model;       // Exif.Image.Model, trimmed
  std::string lens_model;  // Exif.Photo.LensModel, trimmed (interchangeable lenses)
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

// Sensor width (long side, mm) of a camera in psfm's small table of common UAV and survey
// cameras (DJI FC300S/FC300X/FC330/FC6310/FC220/L1D-20c/..., Sony RX100/ILCE, Canon PowerShot
// A3300 IS, ...), by EXIF make and model (case-insensitive); nullopt when not in the table.
std::optional<double> SensorWidthMm(const std::string& make, const std::string& model);

// Where a focal-length prior came from.
enum class FocalSource { kSensorTable, kFocalPlane, k35mm, kDefault };
const char* FocalSourceName(FocalSource source);  // "sensor table", "focal plane resolution", ...

struct FocalPrior {
  double focal_px = 0;
  FocalSource source = FocalSource::kDefault;
};

// Focal length prior in pixels for an image of width x height, in this order:
//   1) FocalLength (mm) / sensor width (mm, SensorWidthMm of make and model) * max(width, height);
//   2) FocalLength (mm) * FocalPlaneXResolution (px/mm), rescaled by width / PixelXDimension
//      when the image was resized after capture;
//   3) FocalLengthIn35mmFilm / 36 mm * max(width, height);
//   4) DefaultFocalLengthPx: 1.2 * max(width, height) (source kDefault; callers warn).
// A value that is not positive and finite falls through to the next rule.
FocalPrior FocalPriorFromExif(const ImageExif& exif, int width, int height);

// Rules 2) and 3) of FocalPriorFromExif; std::nullopt when neither applies.
std::optional<double> FocalLengthPxFromExif(const ImageExif& exif, int width, int height);

}  // namespace psfm
