// The reconstruction as plain data: cameras, images with poses and 2D points, 3D points with
// tracks. Algorithms are free functions (here the few that keep the data consistent; the rest
// live in their own files). Layout and conventions follow COLMAP's sparse model so that
// colmap_io.h is a direct mapping.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>

#include "core/types.h"
#include "geometry/camera.h"
#include "geometry/rigid.h"

namespace psfm {

struct Point2D {
  Eigen::Vector2d xy = Eigen::Vector2d::Zero();  // pixel coordinates (OpenCV convention)
  point3D_t point3D_id = kInvalidPoint3DId;       // the 3D point it observes, if any
  bool HasPoint3D() const { return point3D_id != kInvalidPoint3DId; }
};

struct Image {
  image_t image_id = kInvalidImageId;
  camera_t camera_id = kInvalidCameraId;
  std::string name;            // path relative to the image folder
  bool registered = false;     // true once cam_from_world is meaningful
  Rigid3d cam_from_world;      // pose
  std::vector<Point2D> points2D;
  size_t NumPoints3D() const {
    size_t n = 0;
    for (const auto& p : points2D) n += p.HasPoint3D();
    return n;
  }
};

struct TrackElement {
  image_t image_id = kInvalidImageId;
  point2D_t point2D_idx = kInvalidPoint2DIdx;
  bool operator==(const TrackElement& o) const { return image_id == o.image_id && point2D_idx == o.point2D_idx; }
};

struct Point3D {
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero();  // world coordinates
  Eigen::Matrix<uint8_t, 3, 1> color = Eigen::Matrix<uint8_t, 3, 1>::Zero();  // RGB
  double error = -1.0;  // mean reprojection error of the track, pixels (-1: unknown)
  std::vector<TrackElement> track;
};

struct Reconstruction {
  std::map<camera_t, Camera> cameras;
  std::map<image_t, Image> images;  // ordered: iteration is deterministic
  std::unordered_map<point3D_t, Point3D> points3D;
  point3D_t next_point3D_id = 1;
};

// Adds a 3D point with the given track; links every track element's Point2D to it.
// Precondition: the track's images exist and their point2D indices are in range and free.
point3D_t AddPoint3D(Reconstruction* rec, const Eigen::Vector3d& xyz, std::vector<TrackElement> track);
// Adds one observation to an existing point (and links the Point2D).
void AddObservation(Reconstruction* rec, point3D_t point3D_id, const TrackElement& element);
// Removes one observation; deletes the point if fewer than 2 observations remain.
// Returns true if the point was deleted.
bool DeleteObservation(Reconstruction* rec, image_t image_id, point2D_t point2D_idx);
// Deletes a point and unlinks all its observations.
void DeletePoint3D(Reconstruction* rec, point3D_t point3D_id);
// Merges point b into point a (track union; xyz as the observation-weighted mean).
// Returns the surviving id (a).
point3D_t MergePoints3D(Reconstruction* rec, point3D_t a, point3D_t b);

// Registered image ids in increasing order.
std::vector<image_t> RegisteredImageIds(const Reconstruction& rec);
size_t NumRegisteredImages(const Reconstruction& rec);
size_t NumObservations(const Reconstruction& rec);

// Reprojection error in pixels of a world point observed at xy (infinity if behind the camera):
// the one definition (BA, mapper, merge).
double ReprojectionErrorPx(const Camera& camera, const Rigid3d& cam_from_world, const Eigen::Vector2d& xy,
                           const Eigen::Vector3d& xyz);
// Reprojection error in pixels of one observation (infinity if behind the camera).
double ReprojectionError(const Reconstruction& rec, const Point3D& point, const TrackElement& el);
// True if an observation of the point's track is in the image.
bool TrackHasImage(const Point3D& point, image_t image_id);
// The ids of rec.points3D in increasing order (the hash map's order is not deterministic).
std::vector<point3D_t> SortedPointIds(const Reconstruction& rec);
// Recomputes Point3D::error for every point and returns the mean over all observations.
double UpdateReprojectionErrors(Reconstruction* rec);
// Mean track length (observations per 3D point), 0 if no points.
double MeanTrackLength(const Reconstruction& rec);

// Applies new_from_old to every registered pose and every 3D point.
void TransformReconstruction(const Sim3d& new_from_old, Reconstruction* rec);

}  // namespace psfm
