#include "parallel/merging.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <set>
#include <sstream>

#include "core/check.h"
#include "core/random.h"
#include "core/timer.h"
#include "geometry/similarity.h"
#include "parallel/bidirectional_error.h"

namespace psfm {

void AlignmentOptions::Check() const {
  if (!(max_error_px > 0)) throw InputError("AlignmentOptions.max_error_px must be > 0");
  if (min_common_points < 3) throw InputError("AlignmentOptions.min_common_points must be >= 3");
  if (min_inliers < 3) throw InputError("AlignmentOptions.min_inliers must be >= 3");
  if (!(min_inlier_ratio > 0 && min_inlier_ratio <= 1)) throw InputError("AlignmentOptions.min_inlier_ratio must be in (0, 1]");
  if (max_iterations < 1) throw InputError("AlignmentOptions.max_iterations must be >= 1");
  if (max_correspondences < 0) throw InputError("AlignmentOptions.max_correspondences must be >= 0");
  if (!(diagnostic_threshold_factor >= 1)) throw InputError("AlignmentOptions.diagnostic_threshold_factor must be >= 1");
}

void MergeOptions::Check() const {
  alignment.Check();
  register_remaining.Check();
  self_calibration.Check();
  if (!(filter_max_reproj_error_px > 0)) throw InputError("merge.filter_max_reproj_error_px must be > 0");
  if (!(final_filter_sigmas >= 0)) throw InputError("merge.final_filter_sigmas must be >= 0");
  if (!(final_filter_min_px > 0)) throw InputError("merge.final_filter_min_px must be > 0");
  if (!(final_filter_min_fraction >= 0 && final_filter_min_fraction <= 1))
    throw InputError("merge.final_filter_min_fraction must be in [0, 1]");
  if (max_retry_rounds < 0) throw InputError("merge.max_retry_rounds must be >= 0");
}

namespace {

// Median of r_i (px) over all pairs of `error` under `model`.
double MedianError(const BidirectionalReprojectionError& error, const Sim3d& model) {
  if (error.size() == 0) return 0;
  std::vector<double> r(error.size());
  for (size_t i = 0; i < r.size(); ++i) r[i] = std::sqrt(error.SquaredError(model, i));
  std::nth_element(r.begin(), r.begin() + r.size() / 2, r.end());
  return r[r.size() / 2];
}

// One-to-one inliers among all pairs under `model` at `max_error_px`; *sum_sq gets sum r_i^2
// over all (not only one-to-one) inliers.
std::vector<CommonPoint> InliersUnder(const BidirectionalReprojectionError& error, const std::vector<CommonPoint>& common,
                                      const Sim3d& model, double max_error_px, size_t* num_inliers, double* sum_sq) {
  const double max_sq = max_error_px * max_error_px;
  std::vector<CommonPoint> inliers;
  *sum_sq = 0;
  for (size_t i = 0; i < common.size(); ++i) {
    const double r2 = error.SquaredError(model, i);
    if (r2 > max_sq) continue;
    inliers.push_back(common[i]);
    *sum_sq += r2;
  }
  *num_inliers = inliers.size();
  return UniqueCommonPoints(inliers);
}

RansacReport<Sim3d> RunSimilarityRansac(const BidirectionalReprojectionError& error, const AlignmentOptions& options,
                                        double max_error_px) {
  RansacOptions ransac;
  ransac.max_error = max_error_px;
  ransac.min_inlier_ratio = options.min_inlier_ratio;
  ransac.max_iterations = options.max_iterations;
  ransac.seed = options.seed;
  return EstimateSim3dRansac(error.source_points(), error.reference_points(), ransac, error.AsResidual());
}

// Fills the loose-threshold diagnosis of a failed alignment.
void Diagnose(const BidirectionalReprojectionError& sample_error, const BidirectionalReprojectionError& all_error,
              const std::vector<CommonPoint>& common, const AlignmentOptions& options, AlignmentSummary* summary) {
  summary->loose_threshold_px = options.max_error_px * options.diagnostic_threshold_factor;
  const RansacReport<Sim3d> loose = RunSimilarityRansac(sample_error, options, summary->loose_threshold_px);
  if (!loose.success) return;
  size_t num = 0;
  double sum_sq = 0;
  summary->num_loose_inliers = InliersUnder(all_error, common, loose.model, summary->loose_threshold_px, &num, &sum_sq).size();
  summary->loose_median_error_px = MedianError(all_error, loose.model);
}

}  // namespace

AlignmentReport AlignModels(const Reconstruction& source, const Reconstruction& reference,
                            const std::vector<CommonPoint>& common, const AlignmentOptions& options) {
  options.Check();
  AlignmentReport report;
  AlignmentSummary& summary = report.summary;
  report.num_common_points = summary.num_common_points = common.size();
  summary.num_unique_common_points = UniqueCommonPoints(common).size();
  auto fail = [&](const std::string& why) {
    report.message = summary.message = why;
    return report;
  };
  if (static_cast<int>(common.size()) < options.min_common_points) {
    std::ostringstream s;
    s << common.size() << " common 3D points < " << options.min_common_points;
    return fail(s.str());
  }
  // RANSAC on the most-voted pairs (ties keep the id order of `common`).
  std::vector<CommonPoint> selected = common;
  if (options.max_correspondences > 0 && selected.size() > static_cast<size_t>(options.max_correspondences)) {
    std::stable_sort(selected.begin(), selected.end(),
                     [](const CommonPoint& a, const CommonPoint& b) { return a.num_votes > b.num_votes; });
    selected.resize(options.max_correspondences);
  }
  const BidirectionalReprojectionError sample_error(source, reference, selected);
  const BidirectionalReprojectionError all_error(source, reference, common);
  const RansacReport<Sim3d> fit = RunSimilarityRansac(sample_error, options, options.max_error_px);
  auto describe = [&](const std::string& head) {
    std::ostringstream s;
    s << head << " (" << common.size() << " common points, " << summary.num_unique_common_points << " one-to-one";
    if (summary.scale > 0) s << ", median bidirectional error " << summary.median_error_px << " px";
    Diagnose(sample_error, all_error, common, options, &summary);
    s << "; at " << summary.loose_threshold_px << " px: " << summary.num_loose_inliers << " inliers";
    if (summary.num_loose_inliers > 0) s << ", median error " << summary.loose_median_error_px << " px";
    s << ")";
    return fail(s.str());
  };
  if (!fit.success) return describe("similarity RANSAC found no model");
  // Inliers among all common pairs under the final estimate.
  double sum_sq = 0;
  report.inliers = InliersUnder(all_error, common, fit.model, options.max_error_px, &report.num_inliers, &sum_sq);
  report.rms_error_px = report.num_inliers == 0 ? 0 : std::sqrt(sum_sq / report.num_inliers);
  report.ref_from_source = fit.model;
  summary.num_inliers = report.inliers.size();
  summary.rms_error_px = report.rms_error_px;
  summary.scale = fit.model.scale;
  summary.median_error_px = MedianError(all_error, fit.model);
  if (static_cast<int>(report.inliers.size()) < options.min_inliers) {
    std::ostringstream s;
    s << report.inliers.size() << " similarity inliers < " << options.min_inliers;
    return describe(s.str());
  }
  report.success = true;
  return report;
}

namespace {

// Adds the source's registered images that the reference does not have registered yet.
size_t AddNewImages(const Reconstruction& source, const Sim3d& ref_from_source, Reconstruction* reference) {
  for (const auto& [camera_id, camera] : source.cameras) reference->cameras.emplace(camera_id, camera);
  size_t added = 0;
  for (const auto& [image_id, image] : source.images) {
    if (!image.registered) continue;
    auto it = reference->images.find(image_id);
    if (it != reference->images.end() && it->second.registered) continue;
    PSFM_CHECK(it == reference->images.end() || it->second.NumPoints3D() == 0);
    Image copy = image;
    copy.cam_from_world = TransformPose(ref_from_source, image.cam_from_world);
    for (Point2D& p : copy.points2D) p.point3D_id = kInvalidPoint3DId;
    reference->images[image_id] = std::move(copy);
    ++added;
  }
  return added;
}

}  // namespace

FuseStats FuseModel(const Reconstruction& source, const Sim3d& ref_from_source,
                    const std::vector<CommonPoint>& inliers, Reconstruction* reference) {
  FuseStats stats;
  stats.num_new_images = AddNewImages(source, ref_from_source, reference);
  std::map<point3D_t, point3D_t> target_of;
  for (const CommonPoint& c : inliers) target_of[c.source_point3D_id] = c.reference_point3D_id;

  for (point3D_t sid : SortedPointIds(source)) {
    const Point3D& s = source.points3D.at(sid);
    point3D_t target = kInvalidPoint3DId;
    auto tit = target_of.find(sid);
    if (tit != target_of.end() && reference->points3D.count(tit->second)) target = tit->second;
    std::vector<TrackElement> free;
    for (const TrackElement& el : s.track) {
      auto iit = reference->images.find(el.image_id);
      if (iit == reference->images.end() || !iit->second.registered) continue;
      const Point2D& p2 = iit->second.points2D.at(el.point2D_idx);
      if (!p2.HasPoint3D()) {
        free.push_back(el);
      } else if (target == kInvalidPoint3DId) {
        target = p2.point3D_id;  // shared keypoint of an image in both models
      }
    }
    if (target != kInvalidPoint3DId) {
      size_t added = 0;
      for (const TrackElement& el : free) {
        if (TrackHasImage(reference->points3D.at(target), el.image_id)) continue;
        AddObservation(reference, target, el);
        ++added;
      }
      stats.num_new_observations += added;
      ++stats.num_merged_points;
    } else if (free.size() >= 2) {
      AddPoint3D(reference, ref_from_source * s.xyz, free);
      stats.num_new_observations += free.size();
      ++stats.num_new_points;
    }
  }
  return stats;
}

size_t FilterObservations(double max_error_px, Reconstruction* rec) {
  std::vector<TrackElement> bad;
  for (point3D_t id : SortedPointIds(*rec)) {
    const Point3D& point = rec->points3D.at(id);
    for (const TrackElement& el : point.track)
      if (!(ReprojectionError(*rec, point, el) <= max_error_px)) bad.push_back(el);
  }
  for (const TrackElement& el : bad) DeleteObservation(rec, el.image_id, el.point2D_idx);
  return bad.size();
}

void FilterReprojectionNoise(double sigmas, double min_px, Reconstruction* rec, NoiseFilterReport* report) {
  PSFM_CHECK(rec != nullptr && report != nullptr);
  *report = NoiseFilterReport();
  report->applied = true;
  struct Observation {
    double error_px;     // plain reprojection error
    double studentized;  // error / sqrt(1 - 3 / (2 L)), L the point's track length
    TrackElement el;
  };
  std::vector<Observation> observations;
  std::vector<double> values, studentized;
  double sum = 0;
  for (point3D_t id : SortedPointIds(*rec)) {
    const Point3D& point = rec->points3D.at(id);
    // A BA leaves 1 - 3 / (2 L) of the noise variance in the residuals of a point seen L times
    // (its 3 coordinates absorb 3 of the 2 L measurements); dividing by the root studentizes.
    const double length = static_cast<double>(std::max<size_t>(2, point.track.size()));
    const double scale = 1.0 / std::sqrt(1.0 - 3.0 / (2.0 * length));
    for (const TrackElement& el : point.track) {
      const double e = ReprojectionError(*rec, point, el);
      observations.push_back({e, e * scale, el});
      values.push_back(e);
      studentized.push_back(e * scale);
      sum += e;
    }
  }
  report->num_observations = observations.size();
  if (observations.empty()) return;
  auto median = [](std::vector<double>* v) {
    std::nth_element(v->begin(), v->begin() + v->size() / 2, v->end());
    return (*v)[v->size() / 2];
  };
  report->mean_before_px = sum / observations.size();
  report->median_px = median(&values);
  report->studentized_median_px = median(&studentized);
  report->sigma_px = report->studentized_median_px / 1.1774;  // median of a Rayleigh norm: sigma sqrt(2 ln 2)
  report->threshold_px = std::max(min_px, sigmas * report->sigma_px);
  for (const Observation& o : observations)
    if (!(o.studentized <= sigmas * report->sigma_px) && !(o.error_px <= min_px)) {
      DeleteObservation(rec, o.el.image_id, o.el.point2D_idx);
      ++report->num_removed;
    }
}

}  // namespace psfm
