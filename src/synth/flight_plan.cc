#include "synth/flight_plan.h"

#include <cmath>
#include <cstdio>

#include <Eigen/Geometry>

#include "core/check.h"
#include "core/random.h"

namespace psfm {
namespace {

constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

// Standard normal from a generator by Box–Muller (platform independent, unlike std distributions).
double Gaussian(Rng* rng) {
  const double u1 = (static_cast<double>((*rng)() >> 11) + 0.5) * (1.0 / 9007199254740992.0);
  const double u2 = static_cast<double>((*rng)() >> 11) * (1.0 / 9007199254740992.0);
  return std::sqrt(-2 * std::log(u1)) * std::cos(2 * 3.14159265358979323846 * u2);
}

// world_from_body rotation for heading yaw (rad, from +x): body x = heading, body z = down.
Eigen::Matrix3d WorldFromBody(double yaw) {
  Eigen::Matrix3d r;
  r.col(0) = Eigen::Vector3d(std::cos(yaw), std::sin(yaw), 0);
  r.col(1) = Eigen::Vector3d(std::sin(yaw), -std::cos(yaw), 0);
  r.col(2) = Eigen::Vector3d(0, 0, -1);
  return r;
}

int CountSteps(double extent, double base) { return static_cast<int>(std::floor(extent / base + 1e-9)) + 1; }

}  // namespace

int NumRigSlots(RigType rig) { return rig == RigType::kOblique5 ? 5 : 1; }

void FlightPlanOptions::Check() const {
  if (!(max_x_m >= min_x_m)) throw InputError("FlightPlanOptions.max_x_m must be >= min_x_m");
  if (!(max_y_m >= min_y_m)) throw InputError("FlightPlanOptions.max_y_m must be >= min_y_m");
  if (!(flight_height_m > 0)) throw InputError("FlightPlanOptions.flight_height_m must be > 0");
  if (!(forward_overlap >= 0 && forward_overlap < 0.98))
    throw InputError("FlightPlanOptions.forward_overlap must be in [0, 0.98)");
  if (!(side_overlap >= 0 && side_overlap < 0.98))
    throw InputError("FlightPlanOptions.side_overlap must be in [0, 0.98)");
  if (image_width < 16 || image_height < 16) throw InputError("FlightPlanOptions.image_width/height must be >= 16");
  if (!(focal_px > 0)) throw InputError("FlightPlanOptions.focal_px must be > 0");
  if (!(oblique_tilt_deg >= 0 && oblique_tilt_deg < 80))
    throw InputError("FlightPlanOptions.oblique_tilt_deg must be in [0, 80)");
  if (!(pose_jitter_deg >= 0 && pose_jitter_deg < 30)) throw InputError("FlightPlanOptions.pose_jitter_deg must be in [0, 30)");
  if (!(position_jitter_m >= 0)) throw InputError("FlightPlanOptions.position_jitter_m must be >= 0");
}

Eigen::Matrix3d RigSlotRotation(RigType rig, int slot, double oblique_tilt_deg) {
  PSFM_CHECK(slot >= 0 && slot < NumRigSlots(rig));
  const double a = oblique_tilt_deg * kDegToRad;
  switch (slot) {
    case 1: return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()).toRotationMatrix();   // forward
    case 2: return Eigen::AngleAxisd(-a, Eigen::Vector3d::UnitY()).toRotationMatrix();  // backward
    case 3: return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()).toRotationMatrix();   // left
    case 4: return Eigen::AngleAxisd(-a, Eigen::Vector3d::UnitX()).toRotationMatrix();  // right
    default: return Eigen::Matrix3d::Identity();                                        // nadir
  }
}

FlightPlan PlanFlight(const FlightPlanOptions& o) {
  o.Check();
  FlightPlan plan;
  plan.num_rig_slots = NumRigSlots(o.rig);
  plan.footprint_along_m = o.image_width * o.flight_height_m / o.focal_px;
  plan.footprint_across_m = o.image_height * o.flight_height_m / o.focal_px;
  plan.forward_base_m = plan.footprint_along_m * (1 - o.forward_overlap);
  plan.side_base_m = plan.footprint_across_m * (1 - o.side_overlap);
  plan.num_strips = CountSteps(o.max_y_m - o.min_y_m, plan.side_base_m);
  plan.stations_per_strip = CountSteps(o.max_x_m - o.min_x_m, plan.forward_base_m);
  const double jitter = o.pose_jitter_deg * kDegToRad;
  int station_index = 0;
  for (int strip = 0; strip < plan.num_strips; ++strip) {
    const bool east = strip % 2 == 0;
    for (int k = 0; k < plan.stations_per_strip; ++k, ++station_index) {
      const int station = east ? k : plan.stations_per_strip - 1 - k;
      Rng rng = MakeRng(o.seed, 0x5EED0000ULL + station_index);
      Eigen::Vector3d center(o.min_x_m + station * plan.forward_base_m, o.min_y_m + strip * plan.side_base_m,
                             o.flight_height_m);
      for (int i = 0; i < 3; ++i) center[i] += o.position_jitter_m * Gaussian(&rng);
      Eigen::Vector3d rot_vec;
      for (int i = 0; i < 3; ++i) rot_vec[i] = jitter * Gaussian(&rng);
      const Eigen::Matrix3d world_from_body =
          WorldFromBody(east ? 0.0 : 3.14159265358979323846) *
          Eigen::AngleAxisd(rot_vec.norm(), rot_vec.norm() > 0 ? rot_vec.normalized() : Eigen::Vector3d::UnitZ())
              .toRotationMatrix();
      for (int slot = 0; slot < plan.num_rig_slots; ++slot) {
        const Eigen::Matrix3d world_from_cam = world_from_body * RigSlotRotation(o.rig, slot, o.oblique_tilt_deg);
        PlannedImage im;
        im.cam_from_world.rotation = Eigen::Quaterniond(world_from_cam.transpose()).normalized();
        im.cam_from_world.translation = -(im.cam_from_world.rotation * center);
        im.rig_slot = slot;
        im.strip = strip;
        im.station = station;
        im.station_index = station_index;
        char name[64];
        std::snprintf(name, sizeof(name), "img%05d_c%d", station_index, slot);
        im.name = name + o.image_extension;
        plan.images.push_back(std::move(im));
      }
    }
  }
  return plan;
}

void FitExtentToImageCount(int num_images, FlightPlanOptions* o) {
  if (num_images < 1) throw InputError("number of images must be >= 1");
  o->Check();
  const double fwd = o->image_width * o->flight_height_m / o->focal_px * (1 - o->forward_overlap);
  const double side = o->image_height * o->flight_height_m / o->focal_px * (1 - o->side_overlap);
  const double stations = std::max(1.0, static_cast<double>(num_images) / NumRigSlots(o->rig));
  // Near-square block: strips * side ~ stations_per_strip * fwd.
  const int strips = std::max(1, static_cast<int>(std::lround(std::sqrt(stations * fwd / side))));
  const int per_strip = std::max(1, static_cast<int>(std::lround(stations / strips)));
  o->min_x_m = 0;
  o->min_y_m = 0;
  o->max_x_m = (per_strip - 1) * fwd;
  o->max_y_m = (strips - 1) * side;
}

}  // namespace psfm
