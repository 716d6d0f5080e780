#include "tools/option_flags.h"

namespace psfm::cli {

const std::vector<FieldFlag>& ExtractionFieldFlags() {
  static const std::vector<FieldFlag> table = {
      {"camera_file", "--camera",
       "COLMAP cameras.txt with the calibrated camera(s); none: EXIF focal length, else 1.2 x max side"},
      {"sift.max_num_features", "--max-features",
       "Keypoint locations kept per image (the largest scales), as COLMAP's max_num_features"},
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
      {"gps_crs", "--gps-crs", "Metric CRS for GPS mode (none: UTM zone of the images)"},
      {"gsd_m", "--gsd", "Ground sampling distance for the GSD columns, metres (0: from the model)"},
  };
  return table;
}

}  // namespace psfm::cli
