// Geo-referencing of `psfm reconstruct`'s final model by the images' EXIF GPS (issue 13 item
// 3b/3c), run by default when registered images carry GPS: a RANSAC similarity from camera
// centres to the GPS positions in a local metric frame (mapper/georeference.h
// GeoreferenceWithGps: UTM zone via PROJ, local = UTM - offset), so every output is
// geo-referenced to GPS accuracy without GCPs; optionally (prior_sigma_m > 0) a final global BA
// with one camera-centre prior per GPS inlier image, like COLMAP's pose-prior mapper. GCPs,
// when given, are applied afterwards on this model (psfm reconstruct --gcps) and supersede it.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/fields.h"
#include "features/database.h"
#include "georef/georeference.h"
#include "scene/scene.h"

namespace psfm {

struct GpsAlignmentOptions {
  bool enabled = true;             // align when >= 3 registered images have GPS (false: model frame kept)
  double prior_sigma_m = 0;        // > 0: final BA with GPS camera-centre priors of this std dev, m; 0: off
  double inlier_m = 10.0;          // RANSAC inlier distance camera centre <-> GPS, m (a few GPS sigmas)
  double max_inlier_m = 100.0;     // noisier GPS: the distance adapts up to this (georef/georeference.h
                                   // GeoreferenceOptions::gps_max_inlier_m; = inlier_m: fixed)
  double min_spread_ratio = 0.05;  // GPS positions whose 2nd principal extent is below this fraction of
                                   // the 1st are nearly collinear (one strip): no roll about it, skipped
  std::string crs;                 // metric CRS (PROJ definition); empty: UTM zone of the mean position
  void Check() const;              // throws InputError naming the bad field
};

// The field list (core/fields.h): the CLI flags (tools/field_flags.h), round-trip test.
PSFM_VISIT_FIELDS(GpsAlignmentOptions) {
  PSFM_FIELD(enabled);
  PSFM_FIELD(prior_sigma_m);
  PSFM_FIELD(inlier_m);
  PSFM_FIELD(max_inlier_m);
  PSFM_FIELD(min_spread_ratio);
  PSFM_FIELD(crs);
}

struct GpsAlignmentReport {
  bool attempted = false;         // enabled and some registered image had GPS
  bool success = false;           // the model was transformed into the local frame
  std::string message;
  size_t num_images_with_gps = 0;  // registered images with a GPS prior
  size_t num_inliers = 0;          // of them within inlier_m after the similarity
  bool priors_in_ba = false;
  // Camera centre - GPS over the inliers after alignment (and BA), metres.
  double median_horizontal_m = 0, median_vertical_m = 0;
  double inlier_distance_m = 0;    // the RANSAC inlier distance used (inlier_m, or more for noisier GPS)
  double gps_noise_sigma_m = 0;    // per-axis GPS noise the inliers imply
  GeoreferenceReport georef;       // frame, similarity, per-image residuals, BA summary
  nlohmann::json ToJson() const;   // the "gps_alignment" section of report.json
};

// The field list (core/fields.h) of the report's own figures (georef, written only on success,
// has its own JSON): ToJson, round-trip test.
PSFM_VISIT_FIELDS(GpsAlignmentReport) {
  PSFM_FIELD(attempted);
  PSFM_FIELD(success);
  PSFM_FIELD(message);
  PSFM_FIELD(num_images_with_gps);
  PSFM_FIELD(num_inliers);
  PSFM_FIELD(priors_in_ba);
  PSFM_FIELD(median_horizontal_m);
  PSFM_FIELD(median_vertical_m);
  PSFM_FIELD(inlier_distance_m);
  PSFM_FIELD(gps_noise_sigma_m);
}

// Aligns *model (in place) to the GPS priors of `images` (matched by image id). Failures
// (too few images, collinear positions, RANSAC) leave *model unchanged and report why.
GpsAlignmentReport AlignModelToGps(const std::vector<ImageRecord>& images, const GpsAlignmentOptions& options,
                                   int num_threads, Reconstruction* model);

// Writes offset.txt (CRS and offset, as for GCPs) and gps_residuals.csv into dir, atomically.
void WriteGpsAlignmentOutputs(const GpsAlignmentReport& report, const std::string& dir);

}  // namespace psfm
