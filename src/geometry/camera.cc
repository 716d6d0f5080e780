#include "geometry/camera.h"

#include <Eigen/Geometry>
#include <Eigen/LU>

#include <cmath>
#include <sstream>

#include "core/check.h"

namespace psfm {

Eigen::Vector2d NormalizedToImage(const Camera& camera, const Eigen::Vector2d& n) {
  double xd, yd;
  BrownDistortNormalized(camera.params.data(), n.x(), n.y(), &xd, &yd);
  return {camera.fx() * xd + camera.cx(), camera.fy() * yd + camera.cy()};
}

Eigen::Vector2d ImageToNormalized(const Camera& camera, const Eigen::Vector2d& pixel) {
  const Eigen::Vector2d target((pixel.x() - camera.cx()) / camera.fx(), (pixel.y() - camera.cy()) / camera.fy());
  if (!camera.HasDistortion()) return target;
  // Gauss–Newton on f(x) = distort(x) - target with the analytic 2x2 Jacobian.
  const double* p = camera.params.data();
  Eigen::Vector2d x = target;
  for (int iter = 0; iter < 100; ++iter) {
    const double u = x.x(), v = x.y();
    const double r2 = u * u + v * v;
    const double radial = 1 + r2 * (p[kK1] + r2 * (p[kK2] + r2 * p[kK3]));
    const double dradial = p[kK1] + r2 * (2 * p[kK2] + 3 * r2 * p[kK3]);  // d radial / d r2
    double xd, yd;
    BrownDistortNormalized(p, u, v, &xd, &yd);
    const Eigen::Vector2d f(xd - target.x(), yd - target.y());
    Eigen::Matrix2d J;
    J(0, 0) = radial + 2 * u * u * dradial + 2 * p[kP1] * v + 6 * p[kP2] * u;
    J(0, 1) = 2 * u * v * dradial + 2 * p[kP1] * u + 2 * p[kP2] * v;
    J(1, 0) = 2 * u * v * dradial + 2 * p[kP1] * u + 2 * p[kP2] * v;
    J(1, 1) = radial + 2 * v * v * dradial + 6 * p[kP1] * v + 2 * p[kP2] * u;
    const Eigen::Vector2d step = J.partialPivLu().solve(f);
    x -= step;
    if (step.squaredNorm() < 1e-30) break;
  }
  return x;
}

Eigen::Vector3d ImageToBearing(const Camera& camera, const Eigen::Vector2d& pixel) {
  return ImageToNormalized(camera, pixel).homogeneous().normalized();
}

bool ProjectToImage(const Camera& camera, const Eigen::Vector3d& point_in_cam, Eigen::Vector2d* pixel) {
  return BrownProject(camera.params.data(), point_in_cam.data(), pixel->data());
}

namespace {

const char* const kColmapModels[] = {"SIMPLE_PINHOLE", "PINHOLE", "SIMPLE_RADIAL", "RADIAL", "OPENCV",
                                     "OPENCV_FISHEYE", "FULL_OPENCV", "FOV", "SIMPLE_RADIAL_FISHEYE",
                                     "RADIAL_FISHEYE", "THIN_PRISM_FISHEYE"};
constexpr int kNumColmapModels = 11;

size_t ColmapNumParams(const std::string& model) {
  if (model == "SIMPLE_PINHOLE") return 3;
  if (model == "PINHOLE") return 4;
  if (model == "SIMPLE_RADIAL") return 4;
  if (model == "RADIAL") return 5;
  if (model == "OPENCV") return 8;
  if (model == "FULL_OPENCV") return 12;
  return 0;
}

}  // namespace

int ColmapModelId(const std::string& model) {
  for (int i = 0; i < kNumColmapModels; ++i)
    if (model == kColmapModels[i]) return i;
  return -1;
}

std::string ColmapModelName(int model_id) {
  return (model_id >= 0 && model_id < kNumColmapModels) ? kColmapModels[model_id] : "";
}

Camera CameraFromColmap(camera_t id, const std::string& model, int width, int height,
                        const std::vector<double>& p) {
  const size_t expected = ColmapNumParams(model);
  if (expected == 0)
    throw InputError("camera " + std::to_string(id) + ": COLMAP model " + model +
                     " has no exact Brown equivalent (supported: SIMPLE_PINHOLE, PINHOLE, SIMPLE_RADIAL, "
                     "RADIAL, OPENCV, FULL_OPENCV)");
  if (p.size() != expected) {
    std::ostringstream s;
    s << "camera " << id << ": model " << model << " needs " << expected << " parameters, got " << p.size();
    throw InputError(s.str());
  }
  for (size_t i = 0; i < p.size(); ++i)
    if (!std::isfinite(p[i]))
      throw InputError("camera " + std::to_string(id) + ": model " + model + " parameter " + std::to_string(i) +
                       " is not finite");
  if (!(p[0] > 0) || ((model == "PINHOLE" || model == "OPENCV" || model == "FULL_OPENCV") && !(p[1] > 0)))
    throw InputError("camera " + std::to_string(id) + ": model " + model + " focal length must be > 0");
  Camera c;
  c.camera_id = id;
  c.width = width;
  c.height = height;
  auto& q = c.params;
  q.fill(0.0);
  if (model == "SIMPLE_PINHOLE") {
    q[kFx] = q[kFy] = p[0]; q[kCx] = p[1]; q[kCy] = p[2];
  } else if (model == "PINHOLE") {
    q[kFx] = p[0]; q[kFy] = p[1]; q[kCx] = p[2]; q[kCy] = p[3];
  } else if (model == "SIMPLE_RADIAL") {
    q[kFx] = q[kFy] = p[0]; q[kCx] = p[1]; q[kCy] = p[2]; q[kK1] = p[3];
  } else if (model == "RADIAL") {
    q[kFx] = q[kFy] = p[0]; q[kCx] = p[1]; q[kCy] = p[2]; q[kK1] = p[3]; q[kK2] = p[4];
  } else if (model == "OPENCV") {
    q[kFx] = p[0]; q[kFy] = p[1]; q[kCx] = p[2]; q[kCy] = p[3];
    q[kK1] = p[4]; q[kK2] = p[5]; q[kP1] = p[6]; q[kP2] = p[7];
  } else {  // FULL_OPENCV: fx fy cx cy k1 k2 p1 p2 k3 k4 k5 k6 (rational model)
    if (p[9] != 0 || p[10] != 0 || p[11] != 0)
      throw InputError("camera " + std::to_string(id) +
                       ": FULL_OPENCV with k4/k5/k6 != 0 (rational distortion) has no exact Brown equivalent");
    q[kFx] = p[0]; q[kFy] = p[1]; q[kCx] = p[2]; q[kCy] = p[3];
    q[kK1] = p[4]; q[kK2] = p[5]; q[kP1] = p[6]; q[kP2] = p[7]; q[kK3] = p[8];
  }
  return c;
}

void CameraToColmap(const Camera& c, std::string* model, std::vector<double>* params) {
  const auto& q = c.params;
  if (!c.HasDistortion()) {
    *model = "PINHOLE";
    *params = {q[kFx], q[kFy], q[kCx], q[kCy]};
  } else if (q[kK3] == 0) {
    *model = "OPENCV";
    *params = {q[kFx], q[kFy], q[kCx], q[kCy], q[kK1], q[kK2], q[kP1], q[kP2]};
  } else {
    *model = "FULL_OPENCV";
    *params = {q[kFx], q[kFy], q[kCx], q[kCy], q[kK1], q[kK2], q[kP1], q[kP2], q[kK3], 0, 0, 0};
  }
}

}  // namespace psfm
