// Outputs of `psfm reconstruct`: atomic file writes and the JSON of every
// report the pipeline assembles into report.json (stage times and peak memory, WCDS, clusters,
// jobs, merges, the paper's Table 2 metrics, missing images).
#pragma once

#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/fields.h"
#include "mapper/self_calibration.h"
#include "parallel/jobs.h"
#include "parallel/merging.h"
#include "scene/scene.h"

namespace psfm {

// Writes `contents` to `path` through a temporary file in the same folder and a rename, so a
// reader sees either the old file or the complete new one. Throws InputError if unwritable.
void WriteTextFileAtomic(const std::string& path, const std::string& contents);

// One pipeline stage's record.
struct StageRecord {
  std::string name;              // extract, pairs, match, graph, wcds_clusters, jobs, merge, outputs, ...
  double time_s = 0;             // wall time
  double cpu_s = 0;              // CPU time of this process during the stage, all threads (0: not measured,
                                 // e.g. a stage run as Slurm jobs)
  size_t peak_memory_bytes = 0;  // process peak RSS during the stage (VmHWM after a reset)
  bool skipped = false;          // nothing to do (e.g. features already in the database)
  std::string summary;           // one line for the log
};

// The field list (core/fields.h): report.json's "stages" (StageToJson), round-trip test.
PSFM_VISIT_FIELDS(StageRecord) {
  PSFM_FIELD(name);
  PSFM_FIELD(time_s);
  PSFM_FIELD(cpu_s);
  PSFM_FIELD(peak_memory_bytes);
  PSFM_FIELD(skipped);
  PSFM_FIELD(summary);
}

// The paper's Table 2 figures for one model.
struct ModelMetrics {
  double time_s = 0;                  // end-to-end wall time of the run
  double mean_reprojection_error_px = 0;
  size_t num_images = 0;              // images in the block
  size_t num_registered = 0;          // registered in the final model
  size_t num_points3D = 0;
  size_t num_observations = 0;
  double mean_track_length = 0;
};

// The field list (core/fields.h): report.json's "table2" (MetricsToJson), round-trip test.
PSFM_VISIT_FIELDS(ModelMetrics) {
  PSFM_FIELD(time_s);
  PSFM_FIELD(mean_reprojection_error_px);
  PSFM_FIELD(num_images);
  PSFM_FIELD(num_registered);
  PSFM_FIELD(num_points3D);
  PSFM_FIELD(num_observations);
  PSFM_FIELD(mean_track_length);
}

ModelMetrics ComputeModelMetrics(const Reconstruction& rec, size_t num_images, double time_s);

// The fields (field lists above) and a derived figure: peak_memory_mb, registered_ratio.
nlohmann::json StageToJson(const StageRecord& stage);
nlohmann::json MetricsToJson(const ModelMetrics& metrics);
// The "merge" section, from MergeReport's report field list (parallel/merging.h), and back
// (InputError for a value of the wrong kind).
nlohmann::json MergeReportToJson(const MergeReport& report);
MergeReport MergeReportFromJson(const nlohmann::json& j);
// {"mode": "self-calibrated" | "fixed", "cameras": [{camera_id, width, height, num_observations,
//  refined, frozen, prior: {...}, final: {...}, focal_change_percent, ...}]}, a camera as
// {focal_px, fx, fy, cx, cy, k1, k2, k3, p1, p2}.
nlohmann::json IntrinsicsToJson(bool self_calibration, const std::vector<CameraCalibration>& cameras);
nlohmann::json MissingToJson(const std::map<image_t, std::string>& missing);

}  // namespace psfm
