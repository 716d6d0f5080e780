#include "tools/option_flags.h"

namespace psfm::cli {

const std::vector<FieldFlag>& ExtractionFieldFlags() {
  static const std::vector<FieldFlag> table = {
      {"camera_file", "--camera",
       "COLMAP cameras.txt with the calibrated camera(s); none: EXIF focal length, else 1.2 x max side"},
      {"sift.max_num_features", "--max-features",
       "Keypoint locations kept per image, exactly (the largest scales first); COLMAP's max_num_features keeps whole octaves and so delivers about 25% more at the same value"},
      {"sift.max_num_orientations", "--max-orientations",
       "Descriptors kept per keypoint location, one per dominant orientation (COLMAP: 2); 0: every descriptor "
       "counts against --max-features"},
      {"sift.max_image_size", "--max-image-size",
       "Downscale images whose larger side exceeds this many pixels before detection"},
  };
  return table;
}

const std::vector<FieldFlag>& MatchGraphFieldFlags() {
  static const std::vector<FieldFlag> table = {
      {"min_num_inliers", "--min-inliers",
       "Match-graph edges need this many verified inliers (pairs with fewer are dropped)"},
      {"edge_weight_ratio", "--edge-weight-ratio", "R_ew of Eq. 2: share of the inlier term in the edge weight, [0, 1]"},
  };
  return table;
}

const std::vector<FieldFlag>& WcdsFieldFlags() {
  static const std::vector<FieldFlag> table = {
      {"vertex_weight_ratio", "--vertex-weight-ratio",
       "R_vw of Eq. 5: share of the white-neighbour term in WCDS, [0, 1] (1 = MCDS)"},
  };
  return table;
}

const std::vector<FieldFlag>& ClusteringFieldFlags() {
  static const std::vector<FieldFlag> table = {
      {"cluster_size", "--cluster-size", "Maximum images per normalized-cut cluster"},
  };
  return table;
}

const std::vector<FieldFlag>& RetrievalFieldFlags() {
  static const std::vector<FieldFlag> table = {
      {"top_k", "--top-k", "Images retrieved per query image by the vocabulary tree (capped by N - 1)"},
      {"min_score_ratio", "--score-ratio",
       "Adaptive pair budget: beyond --min-top-k, a retrieved image is kept only if its score is at least this "
       "share of the query's best score (0: the paper's fixed top-K)"},
      {"min_top_k", "--min-top-k", "Adaptive pair budget: images kept per query whatever their score"},
  };
  return table;
}

const std::vector<FieldFlag>& GcpImageSizeFieldFlags() {
  static const std::vector<FieldFlag> table = {
      {"gcp_image_long_side_px", "--gcp-image-size",
       "Long side in pixels of the images the GCP pixel coordinates refer to, if they were picked on resized copies "
       "(e.g. 2400 for older OpenDroneMap runs); 0: full-resolution coordinates"},
  };
  return table;
}

const std::vector<FieldFlag>& GeoreferenceFieldFlags() {
  static const std::vector<FieldFlag> table = {
      {"gcp_sigma_m", "--gcp-sigma-m", "Std. dev. of the surveyed control points, metres"},
      GcpImageSizeFieldFlags().front(),
      {"gps_sigma_m", "--gps-sigma-m", "Std. dev. of the GPS positions, metres"},
      {"gps_ransac.max_error", "--gps-inlier-m", "RANSAC inlier distance between camera centre and GPS position, metres"},
      {"gps_max_inlier_m", "--gps-max-inlier-m",
       "GPS noisier than --gps-inlier-m: RANSAC runs again at 2.2 x the median camera-GPS distance, up to this "
       "many metres (equal to --gps-inlier-m: a fixed distance)"},
      {"gps_crs", "--gps-crs", "Metric CRS for GPS mode (none: UTM zone of the images)"},
      {"gsd_m", "--gsd", "Ground sampling distance for the GSD columns, metres (0: from the model)"},
  };
  return table;
}

// The SurveyOptions flags (tools/field_flags.h), in three runs around the flags that are not
// plain fields (--texel-m, --no-distortion, --no-exif), so --help keeps its order.
const std::vector<FieldFlag>& SurveyFieldFlags() {
  static const std::vector<FieldFlag> table = {
      {"num_images", "--images", "Approximate number of images (rounded to full strips)"},
      {"flight.image_width", "--width", "Image width, pixels"},
      {"flight.image_height", "--height", "Image height, pixels (the flight height is --height-m)"},
      {"flight.focal_px", "--focal-px", "Focal length, pixels"},
      {"flight.flight_height_m", "--height-m", "Flight height above the mean ground, metres"},
      {"flight.forward_overlap", "--forward-overlap", "Forward overlap of nadir footprints (0..1)"},
      {"flight.side_overlap", "--side-overlap", "Side overlap of nadir footprints (0..1)"},
      {"flight.pose_jitter_deg", "--pose-jitter-deg", "Std dev of the attitude jitter, degrees"},
      {"num_gcps", "--num-gcps", "Number of ground control targets painted into the scene"},
      {"num_control", "--num-control", "Number of GCPs listed as control points in control.txt (the rest: check points)"},
      {"gps_sigma_horizontal_m", "--gps-sigma-m", "Std dev of the simulated GPS noise east/north, metres"},
      {"terrain.relief_m", "--relief-m", "Peak-to-peak height of the terrain relief, metres"},
      {"terrain.building_density", "--building-density", "Fraction of the area covered by buildings"},
      {"terrain.max_building_height_m", "--max-building-height-m", "Tallest building, metres"},
      {"render.noise_sigma_dn", "--noise-dn", "Std dev of the sensor noise, 8-bit digital numbers"},
  };
  return table;
}
const std::vector<FieldFlag>& SurveyImageFieldFlags() {
  static const std::vector<FieldFlag> table = {
      {"image_format", "--format", "Image format: jpg (with EXIF GPS) or png"},
      {"jpeg_quality", "--quality", "JPEG quality (1..100)"},
      {"exif_focal_scale", "--exif-focal-scale",
       "EXIF focal length written as this multiple of the true one (a wrong prior, for self-calibration tests)"},
  };
  return table;
}
const std::vector<FieldFlag>& SurveySeedFieldFlags() {
  static const std::vector<FieldFlag> table = {
      {"seed", "--seed", "Seed of the flight jitter, GCP placement, GPS and sensor noise"},
      {"terrain.seed", "--terrain-seed", "Seed of the terrain (relief, buildings, texture)"},
  };
  return table;
}

// The SyntheticBlockOptions flags (tools/field_flags.h), in runs around the flags that are not
// plain fields (--rig, --no-distortion, --threads), so --help keeps its order.
const std::vector<FieldFlag>& BlockSizeFieldFlags() {
  static const std::vector<FieldFlag> table = {
      {"num_images", "--images", "Approximate number of images (rounded to full strips)"}};
  return table;
}
const std::vector<FieldFlag>& BlockFieldFlags() {
  static const std::vector<FieldFlag> table = {
      {"noise_px", "--noise-px", "Std dev of the Gaussian noise on observations (pixels)"},
      {"outlier_ratio", "--outlier-ratio", "Fraction of wrong matches in every pair (0..0.9)"},
      {"points_per_image", "--points-per-image", "Approximate visible 3D points per image"},
      {"flight_height_m", "--height-m", "Flight height above the mean ground, metres"},
      {"forward_overlap", "--forward-overlap", "Along-strip overlap (0..1)"},
      {"side_overlap", "--side-overlap", "Across-strip overlap (0..1)"},
      {"min_pair_matches", "--min-pair-matches", "Drop pairs sharing fewer true points"},
  };
  return table;
}
const std::vector<FieldFlag>& BlockSeedFieldFlags() {
  static const std::vector<FieldFlag> table = {{"seed", "--seed", "Seed of the generator (same seed, same block)"}};
  return table;
}

// The ModelCompareOptions flags (tools/field_flags.h).
const std::vector<FieldFlag>& CompareFieldFlags() {
  static const std::vector<FieldFlag> table = {
      {"max_alignment_error_gsd", "--max-alignment-error-gsd",
       "Alignment inlier threshold on camera-centre distance (GSD units)"},
      {"ransac.seed", "--seed", "Seed of the alignment RANSAC"},
  };
  return table;
}

const std::vector<FieldFlag>& MatchFieldFlags() {
  static const std::vector<FieldFlag> table = {
      {"matching.max_ratio", "--ratio", "Lowe ratio test: max nearest / second-nearest distance"},
      {"matching.max_distance", "--max-distance", "Max descriptor distance (L2 between unit-norm RootSIFT)"},
      {"verification.min_num_inliers", "--min-inliers", "Verified pairs need at least this many inliers"},
      {"verification.max_error_px", "--max-error-px", "Verification inlier threshold, pixels"},
      {"verification.seed", "--seed", "Seed of the RANSAC and k-d tree streams"},
      {"guided_matching", "--guided",
       "Re-match each verified pair's features among the candidates its verified geometry allows (guided matching); "
       "off by default: it adds matches that are off the true geometry (README, session 11)"},
  };
  return table;
}

// The PipelineOptions flags of reconstruct (tools/field_flags.h), in runs around the flags that
// are not plain fields, so --help keeps its order.
const std::vector<FieldFlag>& PipelineInputFieldFlags() {
  static const std::vector<FieldFlag> table = {
      {"image_dir", "--images", "Image folder; none: start from --database, which must have verified matches"},
      {"output_dir", "--output",
       "Output folder (required unless --job): sparse/, model.ply, match_graph.json, wcds.json, clusters.json, "
       "report.json, jobs/; a new or empty folder, or an earlier reconstruct output (resumed)"},
      {"database_path", "--database", "Workspace database (ours or COLMAP's; none: <output>/database.db)"},
  };
  return table;
}
const std::vector<FieldFlag>& PipelineSeedFieldFlags() {
  static const std::vector<FieldFlag> table = {
      {"seed", "--seed", "Seed of every random stream (per job: derived from seed and job index)"},
      {"merge.alignment.max_error_px", "--merge-max-error",
       "Inlier threshold of the merging RANSAC (Eq. 8 bidirectional error), pixels"},
      {"merge.final_filter_sigmas", "--noise-filter-sigmas",
       "After the final BA, remove observations beyond this many sigma of the reprojection noise (sigma from the "
       "median error; never below 1.5 px) and solve the BA again; 0: off (only the 4 px filter)"},
      {"full_job_end_ba", "--full-job-end-ba",
       "Parallel mode: end every job's model with BAs to full convergence (as psfm map does) instead of stopping "
       "them like the intermediate ones (the final BA converges the merged model)"},
      {"job_local_ba", "--job-local-ba",
       "Parallel mode: run a local BA after every registration in the cluster jobs too (as psfm map, the "
       "incremental mode and the WCDS job do); off: the clusters' global BAs refine them while they grow"},
      {"job_global_ba_growth", "--job-global-ba-growth",
       "Parallel mode: the cluster jobs run a global BA each time their model grows by this fraction; 0: the "
       "mapper's (0.2, as the WCDS job, psfm map and the incremental mode)"},
  };
  return table;
}
const std::vector<FieldFlag>& PipelineCalibrationFieldFlags() {
  static const std::vector<FieldFlag> table = {
      {"mapper.self_calibration.refine_principal_point", "--refine-principal-point",
       "With self-calibration, also refine the principal point (off: it stays at the prior's)"},
      {"gps.prior_sigma_m", "--gps-prior-sigma",
       "Std. dev. in metres of EXIF GPS camera positions as priors in a final BA after the GPS alignment "
       "(0: off, the model is only similarity-aligned to the GPS)"},
      {"gps_pair.num_neighbors", "--gps-neighbors",
       "Nearest images by GPS added to the retrieval pairs of each image with GPS"},
  };
  return table;
}

const std::vector<FieldFlag>& SlurmWaitFieldFlags() {
  static const std::vector<FieldFlag> table = {
      {"wait", "--wait",
       "slurm: block until the merge job ends, printing done/running/failed elements; without it psfm prints the "
       "Slurm job ids and returns"},
  };
  return table;
}

const std::vector<FieldFlag>& SlurmJobFieldFlags() {
  static const std::vector<FieldFlag> table = {
      {"partition", "--slurm-partition", "slurm: sbatch --partition of every job; none: the default"},
      {"account", "--slurm-account", "slurm: sbatch --account of every job; none: the default"},
      {"time_limit", "--slurm-time", "slurm: sbatch --time of every job, e.g. 4:00:00; none: the default"},
      {"extra", "--slurm-options", "slurm: more sbatch options for every job, e.g. --qos=long; none: only psfm's own"},
      {"max_running", "--slurm-max-running", "slurm: array elements at once (--array=...%K); 0: no limit"},
      {"mem_per_job_mb", "--slurm-mem",
       "slurm: --mem of an array element in MiB; 0: estimated from the largest job's keypoints"},
      {"merge_mem_mb", "--slurm-merge-mem", "slurm: --mem of the merge job in MiB; 0: estimated from all keypoints"},
  };
  return table;
}

const std::vector<FieldFlag>& SlurmShardFieldFlags() {
  static const std::vector<FieldFlag> table = {
      {"extract_shards", "--slurm-extract-shards",
       "slurm: extraction array elements (image slices); 0: shards of about 10 min of --slurm-shard-cpus (1 s of one "
       "CPU per megapixel of an image; measured 0.71 s), at least --slurm-max-running"},
      {"match_shards", "--slurm-match-shards",
       "slurm: matching array elements (pair slices); 0: shards of about 10 min of --slurm-shard-cpus (1.5 s of one "
       "CPU per pair at 8192 features, x (features/8192)^2; measured 0.93 s), at least --slurm-max-running"},
      {"shard_cpus", "--slurm-shard-cpus", "slurm: --cpus-per-task (threads) of an extraction or matching element"},
      {"shard_mem_mb", "--slurm-shard-mem",
       "slurm: --mem of an extraction or matching element in MiB; 0: estimated (image size, features)"},
      {"poll_s", "--slurm-poll", "slurm: seconds between two looks at the markers and the queue (--wait)"},
  };
  return table;
}

}  // namespace psfm::cli
