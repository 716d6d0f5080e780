// Pixel thresholds on normalized image coordinates (z = 1), the one conversion every RANSAC
// and triangulation threshold in pixels goes through.
#pragma once

#include "geometry/camera.h"

namespace psfm {

// A threshold in pixels divided by the camera's mean focal length.
inline double PixelsToNormalized(double px, const Camera& camera) { return px / camera.MeanFocal(); }
// The threshold of an image pair: divided by the mean of the two cameras' mean focal lengths.
inline double PixelsToNormalized(double px, const Camera& a, const Camera& b) {
  return px / (0.5 * (a.MeanFocal() + b.MeanFocal()));
}

}  // namespace psfm
