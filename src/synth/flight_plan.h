// Lawnmower flight plans for synthetic UAV surveys: parallel strips along x (east), flown in
// alternating directions, stations spaced for the requested forward/side overlap of the nadir
// footprint, with a nadir camera or the five-camera oblique rig of the paper's dataset 1 (nadir +
// four cameras tilted 45° forward / backward / left / right). Poses carry seeded jitter.
//
// Camera convention (OpenCV): x_cam = R x_world + t, the camera looks along +z_cam, image x to the
// right, y down. The nadir camera of an east-bound station has x_cam = east, y_cam = south,
// z_cam = down, so image width spans the along-track direction and image height the across-track
// direction. Footprints are measured on the plane z = 0 (mean ground).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/fields.h"
#include "geometry/rigid.h"

namespace psfm {

enum class RigType { kNadir, kOblique5 };
constexpr int EnumCount(RigType) { return 2; }  // values are 0 .. count - 1 (JSON range check)

// Number of cameras (rig slots) of a rig: 1 or 5.
int NumRigSlots(RigType rig);

struct FlightPlanOptions {
  // Rectangle covered by the strip lines and stations (m, world x/y). The first strip runs along
  // y = min_y_m; strips are added every side base until max_y_m is reached (likewise stations).
  double min_x_m = 0, min_y_m = 0;
  double max_x_m = 200, max_y_m = 200;
  double flight_height_m = 100;    // above the mean ground z = 0
  double forward_overlap = 0.8;    // along-strip overlap of nadir footprints (0..1)
  double side_overlap = 0.7;       // across-strip overlap (0..1)
  int image_width = 1600;          // pixels
  int image_height = 1200;
  double focal_px = 1400;          // focal length of every rig camera, pixels
  RigType rig = RigType::kNadir;
  double oblique_tilt_deg = 45;    // tilt of the four oblique cameras from nadir (deg)
  double pose_jitter_deg = 2.0;    // std dev of the attitude perturbation per axis (deg)
  double position_jitter_m = 1.0;  // std dev of the position perturbation per axis (m)
  std::string image_extension = ".jpg";  // appended to the image names
  uint64_t seed = 1;
  void Check() const;              // throws InputError naming the bad field
};

// The field list (core/fields.h): CLI flags, round-trip test.
PSFM_VISIT_FIELDS(FlightPlanOptions) {
  PSFM_FIELD(min_x_m);
  PSFM_FIELD(min_y_m);
  PSFM_FIELD(max_x_m);
  PSFM_FIELD(max_y_m);
  PSFM_FIELD(flight_height_m);
  PSFM_FIELD(forward_overlap);
  PSFM_FIELD(side_overlap);
  PSFM_FIELD(image_width);
  PSFM_FIELD(image_height);
  PSFM_FIELD(focal_px);
  PSFM_FIELD(rig);
  PSFM_FIELD(oblique_tilt_deg);
  PSFM_FIELD(pose_jitter_deg);
  PSFM_FIELD(position_jitter_m);
  PSFM_FIELD(image_extension);
  PSFM_FIELD(seed);
}

struct PlannedImage {
  Rigid3d cam_from_world;          // exact pose of this camera
  int rig_slot = 0;                // 0 = nadir, 1..4 = forward, backward, left, right
  int strip = 0;                   // strip index (0 = southmost)
  int station = 0;                 // index of the station along its strip
  int station_index = 0;           // global station index (flight order)
  std::string name;                // "img<station_index:05d>_c<rig_slot><ext>", e.g. img00042_c0.jpg
};

struct FlightPlan {
  std::vector<PlannedImage> images;  // flight order; the cameras of one station are consecutive
  int num_rig_slots = 1;
  int num_strips = 0;
  int stations_per_strip = 0;
  double footprint_along_m = 0;    // nadir footprint along track (image width), m
  double footprint_across_m = 0;   // nadir footprint across track (image height), m
  double forward_base_m = 0;       // distance between stations, m
  double side_base_m = 0;          // distance between strips, m
};

// Plans the flight over the options' rectangle.
FlightPlan PlanFlight(const FlightPlanOptions& options);

// Sets options->min/max_x/y_m to a rectangle at the origin whose flight has about num_images
// images (num_images / slots stations, strips and stations chosen for a near-square block).
void FitExtentToImageCount(int num_images, FlightPlanOptions* options);

// Rotation body_from_cam of a rig slot; the body frame is the nadir camera's frame.
Eigen::Matrix3d RigSlotRotation(RigType rig, int slot, double oblique_tilt_deg);

}  // namespace psfm
