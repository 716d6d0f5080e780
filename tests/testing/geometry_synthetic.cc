#include "testing/geometry_synthetic.h"

#include <algorithm>
#include <cmath>

#include "core/random.h"
#include "geometry/essential.h"

namespace psfm::testing {
namespace {

constexpr double kPi = 3.14159265358979323846;

double Uniform(Rng* rng, double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(*rng); }
double Gauss(Rng* rng, double sigma) { return std::normal_distribution<double>(0.0, sigma)(*rng); }

Eigen::Vector3d RandomUnit(Rng* rng) {
  Eigen::Vector3d v(Gauss(rng, 1), Gauss(rng, 1), Gauss(rng, 1));
  return v.normalized();
}

Eigen::Vector2d RandomPixel(Rng* rng, const Camera& c) {
  return {Uniform(rng, 0, c.width - 1), Uniform(rng, 0, c.height - 1)};
}

bool InImage(const Camera& c, const Eigen::Vector2d& px) {
  return px.x() >= 0 && px.y() >= 0 && px.x() <= c.width - 1 && px.y() <= c.height - 1;
}

// Random point 8-12 m in front of a camera at identity, inside the central 90% of the image.
Eigen::Vector3d RandomPointInView(Rng* rng, const Camera& c) {
  const Eigen::Vector2d px(Uniform(rng, 0.05, 0.95) * c.width, Uniform(rng, 0.05, 0.95) * c.height);
  const double depth = Uniform(rng, 8, 12);
  return Eigen::Vector3d(ImageToNormalized(c, px).homogeneous()) * depth;
}

std::vector<char> OutlierFlags(Rng* rng, int n, double outlier_ratio) {
  const int num_outliers = static_cast<int>(std::lround(outlier_ratio * n));
  std::vector<char> inlier(n, 1);
  std::fill(inlier.begin(), inlier.begin() + num_outliers, 0);
  std::shuffle(inlier.begin(), inlier.end(), *rng);
  return inlier;
}

}  // namespace

Camera GeometryTestCamera() { return Camera::Pinhole(1, 4000, 3000, 3000, 3000, 2000, 1500); }

double RotationErrorDeg(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return a.angularDistance(b) * 180.0 / kPi;
}

double DirectionErrorDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * 180.0 / kPi;
}

SyntheticTwoView MakeSyntheticTwoView(uint64_t seed, int num_points, double outlier_ratio, double noise_px,
                                      double baseline_m) {
  Rng rng = MakeRng(seed, 1);
  SyntheticTwoView s;
  s.camera = GeometryTestCamera();
  s.cam2_from_cam1.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(5.0 * kPi / 180, RandomUnit(&rng)));
  // Mostly sideways motion (as along a flight strip), with some forward component.
  const Eigen::Vector3d dir = (Eigen::Vector3d(1, 0.3, 0.2) + 0.2 * RandomUnit(&rng)).normalized();
  s.cam2_from_cam1.translation = baseline_m * dir;
  s.is_inlier = OutlierFlags(&rng, num_points, outlier_ratio);
  while (static_cast<int>(s.points.size()) < num_points) {
    const Eigen::Vector3d X = RandomPointInView(&rng, s.camera);
    Eigen::Vector2d px1, px2;
    if (!ProjectToImage(s.camera, X, &px1) || !ProjectToImage(s.camera, s.cam2_from_cam1 * X, &px2)) continue;
    if (!InImage(s.camera, px2)) continue;
    const size_t i = s.points.size();
    px1 += Eigen::Vector2d(Gauss(&rng, noise_px), Gauss(&rng, noise_px));
    px2 += Eigen::Vector2d(Gauss(&rng, noise_px), Gauss(&rng, noise_px));
    if (!s.is_inlier[i]) px2 = RandomPixel(&rng, s.camera);
    s.points.push_back(X);
    s.pixels1.push_back(px1);
    s.pixels2.push_back(px2);
    s.bearings1.push_back(ImageToBearing(s.camera, px1));
    s.bearings2.push_back(ImageToBearing(s.camera, px2));
  }
  return s;
}

SyntheticAbsolute MakeSyntheticAbsolute(uint64_t seed, int num_points, double outlier_ratio, double noise_px) {
  Rng rng = MakeRng(seed, 2);
  SyntheticAbsolute s;
  s.camera = GeometryTestCamera();
  s.cam_from_world.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(Uniform(&rng, 0, kPi), RandomUnit(&rng)));
  const Eigen::Vector3d center(Uniform(&rng, -50, 50), Uniform(&rng, -50, 50), Uniform(&rng, 80, 120));
  s.cam_from_world.translation = -(s.cam_from_world.rotation * center);
  const Rigid3d world_from_cam = s.cam_from_world.Inverse();
  s.is_inlier = OutlierFlags(&rng, num_points, outlier_ratio);
  for (int i = 0; i < num_points; ++i) {
    const Eigen::Vector3d X_cam = RandomPointInView(&rng, s.camera);
    Eigen::Vector2d px;
    ProjectToImage(s.camera, X_cam, &px);
    px += Eigen::Vector2d(Gauss(&rng, noise_px), Gauss(&rng, noise_px));
    if (!s.is_inlier[i]) px = RandomPixel(&rng, s.camera);
    s.points_world.push_back(world_from_cam * X_cam);
    s.pixels.push_back(px);
    s.bearings.push_back(ImageToBearing(s.camera, px));
  }
  return s;
}

double EpipolarDistancePx(const Eigen::Matrix3d& F, const Eigen::Vector2d& x1, const Eigen::Vector2d& x2) {
  const Eigen::Vector3d l2 = F * x1.homogeneous(), l1 = F.transpose() * x2.homogeneous();
  const double r = x2.homogeneous().dot(l2);
  return 0.5 * (std::abs(r) / l2.head<2>().norm() + std::abs(r) / l1.head<2>().norm());
}

double MeanEpipolarDistancePx(const Eigen::Matrix3d& F, const SyntheticTwoView& s) {
  double sum = 0;
  size_t n = 0;
  for (size_t i = 0; i < s.pixels1.size(); ++i) {
    if (!s.is_inlier[i]) continue;
    sum += EpipolarDistancePx(F, s.pixels1[i], s.pixels2[i]);
    ++n;
  }
  return n ? sum / n : 0;
}

Eigen::Matrix3d TrueFundamental(const SyntheticTwoView& s) {
  Eigen::Matrix3d K;
  K << s.camera.params[kFx], 0, s.camera.params[kCx], 0, s.camera.params[kFy], s.camera.params[kCy], 0, 0, 1;
  const Eigen::Matrix3d Kinv = K.inverse();
  const Eigen::Matrix3d F = Kinv.transpose() * EssentialFromPose(s.cam2_from_cam1) * Kinv;
  return F / F.norm();
}

double ProjectiveDistance(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  const Eigen::Matrix3d an = a / a.norm(), bn = b / b.norm();
  return std::min((an - bn).norm(), (an + bn).norm());
}

}  // namespace psfm::testing
