// Pinhole camera with Brown–Conrady distortion (radial k1 k2 k3, tangential p1 p2), the model of
// the paper (section III-D), Pix4D/Metashape and OpenCV's 5-coefficient model:
//   x = X/Z, y = Y/Z, r2 = x^2 + y^2
//   radial = 1 + k1 r2 + k2 r2^2 + k3 r2^3
//   xd = x radial + 2 p1 x y + p2 (r2 + 2 x^2)
//   yd = y radial + p1 (r2 + 2 y^2) + 2 p2 x y
//   u = fx xd + cx,  v = fy yd + cy      (pixels; origin at the centre of the top-left pixel
//                                         is (0,0), the same as OpenCV; COLMAP uses 0.5 offset
//                                         conventions only in its texture coordinates)
// The templated functions are the single implementation used by BA (Ceres autodiff),
// triangulation checks, the renderer and the tests.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/types.h"

namespace psfm {

// Indices into Camera::params.
enum BrownParam { kFx = 0, kFy, kCx, kCy, kK1, kK2, kK3, kP1, kP2, kNumBrownParams };

struct Camera {
  camera_t camera_id = kInvalidCameraId;
  int width = 0;   // image width, pixels
  int height = 0;  // image height, pixels
  // fx, fy, cx, cy (pixels), k1, k2, k3, p1, p2 (dimensionless). Contiguous for Ceres.
  std::array<double, kNumBrownParams> params{};

  double fx() const { return params[kFx]; }
  double fy() const { return params[kFy]; }
  double cx() const { return params[kCx]; }
  double cy() const { return params[kCy]; }
  bool HasDistortion() const {
    return params[kK1] != 0 || params[kK2] != 0 || params[kK3] != 0 || params[kP1] != 0 || params[kP2] != 0;
  }
  // Mean focal length in pixels, used to turn pixel thresholds into angular ones.
  double MeanFocal() const { return 0.5 * (params[kFx] + params[kFy]); }

  static Camera Pinhole(camera_t id, int width, int height, double fx, double fy, double cx, double cy) {
    Camera c;
    c.camera_id = id;
    c.width = width;
    c.height = height;
    c.params = {fx, fy, cx, cy, 0, 0, 0, 0, 0};
    return c;
  }
};

// Applies Brown distortion to normalized coordinates (x, y) -> (xd, yd).
template <typename T>
inline void BrownDistortNormalized(const T* params, const T& x, const T& y, T* xd, T* yd) {
  const T r2 = x * x + y * y;
  const T radial = T(1) + r2 * (params[kK1] + r2 * (params[kK2] + r2 * params[kK3]));
  const T p1 = params[kP1];
  const T p2 = params[kP2];
  *xd = x * radial + T(2) * p1 * x * y + p2 * (r2 + T(2) * x * x);
  *yd = y * radial + p1 * (r2 + T(2) * y * y) + T(2) * p2 * x * y;
}

// Projects a point in camera coordinates to pixels. Returns false (pixel untouched) when the
// point is not in front of the camera (Z <= 0).
template <typename T>
inline bool BrownProject(const T* params, const T* point_in_cam, T* pixel) {
  if (!(point_in_cam[2] > T(0))) return false;
  const T x = point_in_cam[0] / point_in_cam[2];
  const T y = point_in_cam[1] / point_in_cam[2];
  T xd, yd;
  BrownDistortNormalized(params, x, y, &xd, &yd);
  pixel[0] = params[kFx] * xd + params[kCx];
  pixel[1] = params[kFy] * yd + params[kCy];
  return true;
}

// Projects without the cheirality test (for residuals, where the sign is handled by the caller).
template <typename T>
inline void BrownProjectUnchecked(const T* params, const T* point_in_cam, T* pixel) {
  const T x = point_in_cam[0] / point_in_cam[2];
  const T y = point_in_cam[1] / point_in_cam[2];
  T xd, yd;
  BrownDistortNormalized(params, x, y, &xd, &yd);
  pixel[0] = params[kFx] * xd + params[kCx];
  pixel[1] = params[kFy] * yd + params[kCy];
}

// Pixel -> normalized image coordinates (x, y) with z = 1, by Gauss–Newton on the distortion
// (converges over the whole image for the distortions of real lenses; max_iterations of 20
// reaches 1e-12 normalized units). Returns the undistorted normalized point.
Eigen::Vector2d ImageToNormalized(const Camera& camera, const Eigen::Vector2d& pixel);
// Normalized coordinates -> pixel (distortion applied).
Eigen::Vector2d NormalizedToImage(const Camera& camera, const Eigen::Vector2d& normalized);
// Pixel -> unit bearing vector in the camera frame.
Eigen::Vector3d ImageToBearing(const Camera& camera, const Eigen::Vector2d& pixel);
// Camera-frame point -> pixel; false if behind the camera.
bool ProjectToImage(const Camera& camera, const Eigen::Vector3d& point_in_cam, Eigen::Vector2d* pixel);

// COLMAP camera models that convert exactly to Brown: SIMPLE_PINHOLE, PINHOLE, SIMPLE_RADIAL,
// RADIAL, OPENCV, FULL_OPENCV (the latter only when k4 = k5 = k6 = 0).
// Throws InputError naming the model and the offending parameter when there is no exact mapping.
Camera CameraFromColmap(camera_t id, const std::string& model, int width, int height,
                        const std::vector<double>& params);
// Writes the smallest exact COLMAP model (PINHOLE if undistorted, OPENCV if k3 = 0, else
// FULL_OPENCV) and its parameter list.
void CameraToColmap(const Camera& camera, std::string* model, std::vector<double>* params);
// COLMAP model id (as in cameras.bin) for a model name, or -1 if unknown.
int ColmapModelId(const std::string& model);
// COLMAP model name for a model id, or "" if unknown.
std::string ColmapModelName(int model_id);

}  // namespace psfm
