// The FieldFlag tables (tools/field_flags.h) of the library options that several commands
// expose: one entry per flag, so the flag name, its help and the flag named in Check() errors
// are written once for extract and reconstruct (feature extraction), graph and reconstruct
// (match graph, WCDS, clusters), pairs and reconstruct (retrieval budget), georef and
// reconstruct (GCP image size); and the tables of synth, synth-block and compare, here so that
// tests/tools/field_flags_test.cc checks every table.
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
// SurveyOptions of psfm synth, in three runs around the flags that are not plain fields
// (--texel-m, --no-distortion, --no-exif) so that --help keeps its order: --images .. --noise-dn;
// --format, --quality; --seed, --terrain-seed.
const std::vector<FieldFlag>& SurveyFieldFlags();
const std::vector<FieldFlag>& SurveyImageFieldFlags();
const std::vector<FieldFlag>& SurveySeedFieldFlags();
// SyntheticBlockOptions of psfm synth-block, in runs around --rig, --no-distortion and
// --threads: --images; --noise-px .. --min-pair-matches; --seed.
const std::vector<FieldFlag>& BlockSizeFieldFlags();
const std::vector<FieldFlag>& BlockFieldFlags();
const std::vector<FieldFlag>& BlockSeedFieldFlags();
// ModelCompareOptions of psfm compare: --max-alignment-error-gsd, --seed.
const std::vector<FieldFlag>& CompareFieldFlags();
// MatchingOptions of psfm match: --ratio, --max-distance, --min-inliers, --max-error-px, --seed,
// --guided.
const std::vector<FieldFlag>& MatchFieldFlags();
// PipelineOptions of psfm reconstruct, in runs around the flags that are not plain fields (the
// shared tables above, --mode, --threads, --track-completion, --intrinsics, --no-gps) so that
// --help keeps its order: --images, --output, --database; --seed, --merge-max-error;
// --refine-principal-point, --gps-prior-sigma, --gps-neighbors.
const std::vector<FieldFlag>& PipelineInputFieldFlags();
const std::vector<FieldFlag>& PipelineSeedFieldFlags();
const std::vector<FieldFlag>& PipelineCalibrationFieldFlags();
// SlurmOptions of psfm reconstruct, in runs around the executor flags that are not its fields
// (--resume, --merge-only, --slurm-prepare): --wait; --slurm-partition .. --slurm-merge-mem;
// --slurm-extract-shards .. --slurm-shard-mem, --slurm-poll.
const std::vector<FieldFlag>& SlurmWaitFieldFlags();
const std::vector<FieldFlag>& SlurmJobFieldFlags();
const std::vector<FieldFlag>& SlurmShardFieldFlags();

}  // namespace psfm::cli
