// The state of one incremental reconstruction: the Reconstruction being built, the
// correspondence graph it grows on, and the incremental bookkeeping the stages share
// (per-feature count of correspondences that already have a 3D point, per-image number of
// "visible" triangulated points for the next-best-view choice, registration trials). Every
// change of observations goes through the functions below so the counters stay consistent.
#pragma once

#include <set>
#include <vector>

#include <Eigen/Core>

#include "mapper/mapper_options.h"
#include "scene/correspondence_graph.h"
#include "scene/mapper_input.h"
#include "scene/scene.h"

namespace psfm {

struct MapperState {
  const MapperInput* input = nullptr;
  const CorrespondenceGraph* graph = nullptr;
  Reconstruction rec;  // holds every input image; only registered ones carry observations
  // Per global feature (graph.FeatureIndex): undistorted normalized coordinates (z = 1).
  std::vector<Eigen::Vector2d> normalized;
  // Per global feature: number of its correspondences that observe a 3D point.
  std::vector<int> num_tri_corrs;
  // Per image index: number of features with num_tri_corrs > 0 ("visible" 3D points).
  std::vector<int> num_visible;
  // Per image index: failed registration attempts, and num_visible at the last failure.
  std::vector<int> num_reg_trials;
  std::vector<int> visible_at_last_failure;
  // Per image index: registered in an earlier model (excluded from this one).
  std::vector<char> used;
  size_t num_registered = 0;
  // Cameras that left their self-calibration bounds: reset to the prior and fixed.
  std::set<camera_t> frozen_cameras;
  // Automatic principal-point refinement of this model (mapper/self_calibration.h).
  PrincipalPointState principal_point;
};

// Builds the state for a new model over `input` (all images unregistered). `used` marks the
// images already taken by earlier models (by image index); normalized coordinates are
// computed on num_threads threads.
MapperState MakeMapperState(const MapperInput& input, const CorrespondenceGraph& graph,
                            const std::vector<char>& used, const std::vector<Eigen::Vector2d>& normalized);
// The state of an existing model over `input`: rec's images must include every image of the
// graph with the same keypoints; its registered images and points are taken over, and the
// per-feature counters are computed from its tracks. For track completion after merging.
MapperState MakeMapperStateFromModel(const MapperInput& input, const CorrespondenceGraph& graph, Reconstruction rec,
                                     const std::vector<Eigen::Vector2d>& normalized);
// Undistorted normalized coordinates of every feature of the graph (indexed by FeatureIndex).
std::vector<Eigen::Vector2d> ComputeNormalizedFeatures(const MapperInput& input, const CorrespondenceGraph& graph,
                                                       int num_threads);

// Recomputes the normalized coordinates of the features of every image with a camera in
// `cameras`, from s->rec.cameras (after self-calibration changed them).
void UpdateNormalizedFeatures(const std::set<camera_t>& cameras, int num_threads, MapperState* s);

const Eigen::Vector2d& Normalized(const MapperState& s, image_t image_id, point2D_t idx);
// Pixel reprojection error of a world point in an image (infinity when behind the camera).
double ReprojectionErrorPx(const MapperState& s, image_t image_id, point2D_t idx, const Eigen::Vector3d& xyz);

void RegisterImagePose(MapperState* s, image_t image_id, const Rigid3d& cam_from_world);
// Deletes the image's observations and marks it unregistered.
void DeregisterImage(MapperState* s, image_t image_id);
point3D_t AddPointWithTrack(MapperState* s, const Eigen::Vector3d& xyz, const std::vector<TrackElement>& track);
void AddPointObservation(MapperState* s, point3D_t point3D_id, const TrackElement& el);
// Deletes one observation (and the point when fewer than two remain).
void DeletePointObservation(MapperState* s, image_t image_id, point2D_t idx);
void DeletePoint(MapperState* s, point3D_t point3D_id);
// Merges b into a (no image may observe both); returns a.
point3D_t MergePoints(MapperState* s, point3D_t a, point3D_t b);

// Largest ray angle (degrees) between any two observations of the point.
double MaxTriangulationAngleDeg(const MapperState& s, const Point3D& point);

}  // namespace psfm
