// Reading images and the camera (intrinsics) of each image.
//
// Orientation decision: psfm IGNORES the EXIF Orientation tag. Images are decoded with OpenCV's
// IMREAD_IGNORE_ORIENTATION, i.e. in the stored pixel frame (row 0 = first stored row). All
// keypoints, cameras (width, height, principal point) and GCP pixel coordinates refer to that
// frame, which is also the frame of OpenDroneMap's gcp_list.txt and of drone cameras (which
// store nadir images unrotated). A rotated-by-tag image is therefore processed as stored.
//
// Pixel convention: OpenCV's, (0, 0) is the centre of the top-left pixel (see geometry/camera.h).
#pragma once

#include <cstdint>
#include <istream>
#include <optional>
#include <string>
#include <vector>

#include "geometry/camera.h"

namespace psfm {

// 8-bit grey image, row-major, width * height bytes.
struct GrayImage {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> pixels;
  uint8_t at(int x, int y) const { return pixels[static_cast<size_t>(y) * width + x]; }
};

// Decodes `path` as 8-bit grey (stored pixel frame, see above). Returns std::nullopt and sets
// *error (if given) when the file is not an image OpenCV can decode or is truncated (a JPEG
// whose entropy-coded data ends before the EOI marker; OpenCV would silently pad it with grey).
std::optional<GrayImage> ReadGrayImage(const std::string& path, std::string* error = nullptr);

// True if `path` starts like a JPEG (FF D8) but has no EOI marker after its scan data.
bool IsTruncatedJpeg(const std::string& path);

// Parses a COLMAP cameras.txt ("CAMERA_ID MODEL WIDTH HEIGHT PARAMS..." per line, '#' comments).
// Supported models: those CameraFromColmap maps exactly. Numbers are taken as they are (no
// 0.5-pixel shift of the principal point). Throws InputError naming the file and line number
// for an unknown model, a wrong parameter count, a non-number, a duplicate id or an empty file.
std::vector<Camera> ReadCamerasText(const std::string& path);
// Same, for the content of such a file; `source` names it in messages.
std::vector<Camera> ParseCamerasText(std::istream& in, const std::string& source);

// Fallback focal length when neither a camera file nor EXIF gives one, in pixels:
// 1.2 * max(width, height) (COLMAP's default_focal_length_factor). Such cameras are written
// with prior_focal_length = 0.
constexpr double kDefaultFocalFactor = 1.2;
inline double DefaultFocalLengthPx(int width, int height) {
  return kDefaultFocalFactor * (width > height ? width : height);
}

// Pinhole camera with focal f (pixels) and the principal point at the image centre
// ((w - 1) / 2, (h - 1) / 2) in the pixel convention above.
Camera CenteredPinholeCamera(int width, int height, double focal_px);

}  // namespace psfm
