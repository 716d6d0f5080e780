// The FieldFlag tables (tools/field_flags.h) of the library options that several commands
// expose: one entry per flag, so the flag name, its help and the flag named in Check() errors
// are written once for extract and reconstruct (feature extraction), graph and reconstruct
// (match graph, WCDS, clusters), pairs and reconstruct (retrieval budget), georef and
// reconstruct (GCP image size).
#pragma once

#include <vector>

#include "tools/field_flags.h"

namespace psfm::cli {

// ExtractionOptions: --camera and the SIFT flags --max-features, --max-orientations,
// --max-image-size.
const std::vector<FieldFlag>& ExtractionFieldFlags();
// MatchGraphOptions: --min-inliers, --edge-weight-ratio.
const std::vector<FieldFlag>& MatchGraphFieldFlags();
// WcdsOptions: --vertex-weight-ratio.
const std::vector<FieldFlag>& WcdsFieldFlags();
// NormalizedCutOptions: --cluster-size.
const std::vector<FieldFlag>& ClusteringFieldFlags();
// RetrievalOptions: --top-k, --score-ratio, --min-top-k.
const std::vector<FieldFlag>& RetrievalFieldFlags();
// GeoreferenceOptions: --gcp-image-size (georef and reconstruct).
const std::vector<FieldFlag>& GcpImageSizeFieldFlags();
// GeoreferenceOptions of psfm georef: --gcp-sigma-m, --gcp-image-size, --gps-sigma-m,
// --gps-inlier-m, --gps-crs, --gsd.
const std::vector<FieldFlag>& GeoreferenceFieldFlags();

}  // namespace psfm::cli
