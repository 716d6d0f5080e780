// Synthetic UAV blocks with exact ground truth, at track level (no images): procedural terrain
// with relief and box buildings, a lawnmower flight with a nadir camera or a five-camera
// oblique rig (nadir + four 45° cameras, as the paper's dataset 1), and per-image noisy
// observations with a given ratio of outlier matches. Deterministic for a seed.
#pragma once

#include <string>
#include <vector>

#include "core/fields.h"
#include "features/database.h"
#include "scene/mapper_input.h"
#include "scene/scene.h"
#include "synth/flight_plan.h"
#include "synth/terrain.h"

namespace psfm {

// RigType (kNadir, kOblique5) is defined in synth/flight_plan.h.

struct SyntheticBlockOptions {
  int num_images = 250;            // approximate number of images (rounded to full strips)
  RigType rig = RigType::kNadir;
  double flight_height_m = 100;    // above mean ground
  double forward_overlap = 0.8;    // along-strip overlap of nadir footprints (0..1)
  double side_overlap = 0.7;       // across-strip overlap (0..1)
  int image_width = 1600;          // pixels
  int image_height = 1200;
  double focal_px = 1400;
  bool distortion = true;          // Brown distortion on the cameras
  double pose_jitter_deg = 2.0;    // random attitude perturbation (deg) per image
  double position_jitter_m = 1.0;  // random position perturbation (m)
  int points_per_image = 1500;     // approximate visible 3D points per image
  double noise_px = 0.5;           // std dev of Gaussian noise on observations
  double outlier_ratio = 0.15;     // fraction of wrong matches among each pair's matches
  int min_pair_matches = 30;       // pairs sharing fewer true points are not listed
  double distractor_ratio = 0.1;   // unmatched extra keypoints per image, fraction of its observations
  double oblique_tilt_deg = 45;    // tilt of the four oblique cameras (kOblique5)
  int num_threads = 0;             // visibility workers (<= 0: all cores); results do not depend on it
  uint64_t seed = 1;
  TerrainOptions terrain;          // sized automatically to the flight when extent is 0
  void Check() const;              // throws InputError naming the bad field
};

// The field list (core/fields.h): CLI flags, round-trip test.
PSFM_VISIT_FIELDS(SyntheticBlockOptions) {
  PSFM_FIELD(num_images);
  PSFM_FIELD(rig);
  PSFM_FIELD(flight_height_m);
  PSFM_FIELD(forward_overlap);
  PSFM_FIELD(side_overlap);
  PSFM_FIELD(image_width);
  PSFM_FIELD(image_height);
  PSFM_FIELD(focal_px);
  PSFM_FIELD(distortion);
  PSFM_FIELD(pose_jitter_deg);
  PSFM_FIELD(position_jitter_m);
  PSFM_FIELD(points_per_image);
  PSFM_FIELD(noise_px);
  PSFM_FIELD(outlier_ratio);
  PSFM_FIELD(min_pair_matches);
  PSFM_FIELD(distractor_ratio);
  PSFM_FIELD(oblique_tilt_deg);
  PSFM_FIELD(num_threads);
  PSFM_FIELD(seed);
  PSFM_FIELD(terrain);
}

// What the generator produced (for tests and the CLI summary).
struct SyntheticBlockStats {
  size_t num_images = 0;
  size_t num_points3D = 0;         // ground-truth points (>= 2 observations)
  size_t num_observations = 0;     // ground-truth track elements
  size_t num_keypoints = 0;        // all keypoints, observations + single views + distractors
  size_t num_pairs = 0;            // listed image pairs
  size_t num_true_matches = 0;     // matches between two observations of one 3D point
  size_t num_outlier_matches = 0;  // wrong matches added (random free keypoints)
  double seconds = 0;              // wall-clock generation time
};

struct SyntheticBlock {
  Reconstruction ground_truth;     // exact cameras, poses and 3D points (tracks = true observations)
  MapperInput input;               // noisy keypoints + matches (with outliers) for the mapper
  double gsd_m = 0;                // ground sampling distance of the nadir camera at mean height
  Terrain terrain;
  FlightPlan flight;               // the planned flight (image i of the plan has image_id i + 1)
  SyntheticBlockOptions options;   // the options used (seeds the database descriptors)
  SyntheticBlockStats stats;
};

// Image ids are 1..N in flight order, camera ids 1..slots (one camera per rig slot). Keypoints of
// an image are its noisy observations (shuffled) plus distractors; ground_truth.images[i].points2D
// are exactly input.images[i].keypoints, linked to the true 3D points. Matches of a pair are all
// shared true points plus round(n r / (1 - r)) one-to-one wrong matches between keypoints not
// otherwise matched in the pair, shuffled. Throws InputError on bad options.
SyntheticBlock GenerateSyntheticBlock(const SyntheticBlockOptions& options);

// Writes cameras, images, keypoints, (random) descriptors, raw matches and two-view geometries
// (config kCalibrated, inliers = all listed matches, E and F from the true poses) so the block is
// a COLMAP-format workspace. Descriptors are random but consistent: the observations of one 3D
// point share a base descriptor plus small noise, so a descriptor matcher re-finds the tracks.
void WriteSyntheticBlockToDatabase(const SyntheticBlock& block, Database* database);

}  // namespace psfm
