// Feature extraction over a folder of images into the workspace database (issue 3).
//
// Images: every regular file under the folder (recursively, following symbolic links to files
// and folders, a link back to an enclosing folder excepted; hidden files excluded), named by
// their path relative to the folder with '/' separators, processed in name order. Files that
// are not decodable images (or truncated JPEGs), images smaller than min_image_side_px and
// images with fewer than min_num_features features (blank, featureless) are skipped and
// reported by name with the reason.
// Cameras, in this order:
//   1) a camera file (COLMAP cameras.txt): with one camera every image uses it; with several, an
//      image uses the first camera of its width x height. In both cases an image whose size
//      differs from its camera's (a wrong camera file) is reported and skipped, not silently
//      given wrong intrinsics. Written with prior_focal_length = 1.
//   2) EXIF focal length (FocalPriorFromExif: sensor-width table, focal-plane resolution, 35 mm
//      equivalent) -> prior_focal_length = 1;
//   3) fallback DefaultFocalLengthPx (1.2 * max side) -> prior_focal_length = 0, with a warning
//      in ExtractionSummary::warnings.
//   Without a camera file, one camera per (EXIF make, model, lens model, focal length, width,
//   height) group, so images of different sizes or lenses never share a camera; principal point
//   at the image centre, no distortion (self-calibration refines focal, k1, k2 in the mapper).
//   Cameras already in the database with the same values are reused (once per group).
// EXIF GPS goes to ImageRecord::gps_prior.
// Resume and crash safety: an image whose keypoints and descriptors are already in the
// database is skipped; each image (camera, image row, keypoints, descriptors) is committed in
// its own transaction, so an interrupted run loses at most the images in flight.
// Determinism: images are decoded and described in parallel in chunks, but written in name
// order, so image and camera ids do not depend on the number of threads.
#pragma once

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "core/fields.h"
#include "core/progress.h"
#include "features/database.h"
#include "features/exif.h"
#include "features/sift.h"

namespace psfm {

struct ExtractionOptions {
  SiftOptions sift;
  std::string camera_file;  // optional COLMAP cameras.txt; empty = EXIF / default focal
  int num_threads = 0;      // worker threads; <= 0 means all cores
  int min_image_side_px = 32;  // smaller images (width or height, pixels) are skipped
  int min_num_features = 16;   // images with fewer features (count) are skipped as featureless
  void Check() const;       // throws InputError naming the bad field
};

// The field list (core/fields.h): the CLI flags (tools/field_flags.h), round-trip test.
PSFM_VISIT_FIELDS(ExtractionOptions) {
  PSFM_FIELD(sift);
  PSFM_FIELD(camera_file);
  PSFM_FIELD(num_threads);
  PSFM_FIELD(min_image_side_px);
  PSFM_FIELD(min_num_features);
}

struct ExtractionSummary {
  size_t num_files = 0;             // regular files found in the folder
  size_t num_extracted = 0;         // images written in this run
  size_t num_already_done = 0;      // skipped because their features were in the database
  std::vector<std::pair<std::string, std::string>> failed;  // (file name, reason), skipped
  size_t num_features = 0;          // features written in this run
  size_t num_cameras_created = 0;
  std::vector<std::string> warnings;  // e.g. cameras given the default focal length
  double seconds = 0;               // wall time
};

// Throws InputError if the folder does not exist or has no files, or for a bad camera file.
// progress: stage "extract", (images processed, images to process).
ExtractionSummary ExtractFeatures(const std::string& image_dir, Database* database, const ExtractionOptions& options,
                                  const ProgressCallback& progress = {});

// ExtractFeatures in two halves, for a cluster that describes shards of the images on many
// nodes and writes the database once (the Slurm executor): DescribeImages decodes and
// describes images without a database; ExtractionWriter writes described images exactly as
// ExtractFeatures does. Describing the images in shards and writing all of them in name order
// gives the database of ExtractFeatures (same ids, cameras, keypoints and descriptors).
struct DescribedImage {
  std::string name;    // relative to the image folder
  bool ok = false;     // false: skipped, error says why
  std::string error;
  int width = 0, height = 0;
  ImageExif exif;
  SiftFeatures features;
};

// Decodes and describes image_dir/names[i] on options.num_threads threads; results in the
// order of names. progress: stage "extract".
std::vector<DescribedImage> DescribeImages(const std::string& image_dir, const std::vector<std::string>& names,
                                           const ExtractionOptions& options, const ProgressCallback& progress = {});

class ExtractionWriter {
 public:
  // Throws InputError for a bad camera file (options.camera_file).
  ExtractionWriter(Database* database, const ExtractionOptions& options);
  ~ExtractionWriter();
  // Writes one image (camera, image row, keypoints, descriptors) in its own transaction, or
  // adds it to summary->failed; an image whose features are already stored is only counted
  // (num_already_done). Call in name order.
  void Write(DescribedImage& image, ExtractionSummary* summary);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The relative names of the candidate files of ExtractFeatures, sorted. Throws InputError if
// the folder does not exist or cannot be listed.
std::vector<std::string> ListImageFiles(const std::string& image_dir);

}  // namespace psfm
