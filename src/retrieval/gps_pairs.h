// Match-pair selection by GPS: each image with an EXIF GPS position is paired with its spatial
// neighbours in a local east-north-up frame (geometry/geodesy.h), the way COLMAP's spatial
// matcher does, as a complement to vocabulary-tree retrieval (pair_selection.h). Rule: the
// `num_neighbors` nearest images plus every image within a radius, the radius being
// radius_ratio x the median (over images) distance to the num_neighbors-th nearest image, or
// max_distance_m when given. The k nearest serve sparse areas (block edges); the radius serves
// dense ones (strips flown twice, rigs, hovering), where k images cover too little ground.
// Distances are horizontal by default: drone EXIF altitudes are often barometric or relative.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "core/fields.h"
#include "core/types.h"
#include "features/database.h"
#include "features/pairs_io.h"

namespace psfm {

struct GpsPairOptions {
  // Defaults measured on psfm's rendered nadir surveys with GPS sigma 3 m (tests/retrieval/
  // pair_selection_test.cc): recall of the pairs sharing >= 30% of their footprint 1.000 at
  // 80/70% forward/side overlap and 0.984 at 85/80% (k = 20: 0.996 and 0.841; COLMAP's spatial
  // matcher takes 50).
  int num_neighbors = 30;      // nearest images per image, >= 1 (capped by N - 1)
  double radius_ratio = 1.0;   // automatic radius = this x median distance to the k-th nearest, >= 0
  double max_distance_m = 0;   // > 0: radius in metres instead of the automatic one
  bool use_altitude = false;   // true: 3D distance; false: east/north only
  int num_threads = -1;        // <= 0: all cores
  void Check() const;          // throws InputError naming the bad field
};

// The field list (core/fields.h): the CLI flags (tools/field_flags.h), round-trip test.
PSFM_VISIT_FIELDS(GpsPairOptions) {
  PSFM_FIELD(num_neighbors);
  PSFM_FIELD(radius_ratio);
  PSFM_FIELD(max_distance_m);
  PSFM_FIELD(use_altitude);
  PSFM_FIELD(num_threads);
}

// Pure kernel: pairs (id1 < id2, sorted, unique) of the given images at the given ENU
// positions (metres, same order as ids). *radius_m receives the radius used when not null.
// Deterministic and independent of the thread count; ties broken by the lower index.
ImagePairList GpsNeighborPairs(const std::vector<image_t>& image_ids, const std::vector<Eigen::Vector3d>& enu,
                               const GpsPairOptions& options, double* radius_m = nullptr);

struct GpsPairReport {
  ImagePairList pairs;
  size_t num_images = 0;           // images in the database
  size_t num_images_with_gps = 0;  // of them with a finite EXIF GPS prior (the only ones paired)
  double radius_m = 0;             // radius used
};

// Database driver: reads every image's GPS prior, converts to ENU at the mean position and runs
// GpsNeighborPairs. Images without GPS get no pairs.
GpsPairReport SelectGpsPairs(const Database& database, const GpsPairOptions& options);

// Number of images of the database with a GPS prior.
size_t CountImagesWithGps(const Database& database);

}  // namespace psfm
