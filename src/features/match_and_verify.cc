// The matching stage: blocks of pairs, putative matching and verification in parallel,
// one transaction per block. See MatchAndVerifyPairs in matcher.h.
#include <algorithm>
#include <atomic>
#include <map>
#include <set>
#include <unordered_set>

#include "core/check.h"
#include "core/random.h"
#include "core/thread_pool.h"
#include "core/timer.h"
#include "features/guided_matching.h"
#include "features/matcher.h"

namespace psfm {

void MatchingOptions::Check() const {
  matching.Check();
  verification.Check();
  if (max_images_per_block < 2) throw InputError("MatchingOptions.max_images_per_block must be >= 2");
}

std::vector<std::pair<image_t, image_t>> ExhaustivePairs(const Database& database) {
  const std::vector<ImageRecord> images = database.ReadAllImages();
  std::vector<std::pair<image_t, image_t>> pairs;
  for (size_t i = 0; i < images.size(); ++i)
    for (size_t j = i + 1; j < images.size(); ++j) pairs.emplace_back(images[i].image_id, images[j].image_id);
  return pairs;
}

namespace {

using PairTask = VerifiedPair;  // matched: putative matching needed (no raw matches stored)

// Splits tasks (sorted by (id1, id2)) into consecutive blocks touching at most max_images images.
std::vector<std::pair<size_t, size_t>> MakeBlocks(const std::vector<PairTask>& tasks, int max_images) {
  std::vector<std::pair<size_t, size_t>> blocks;
  std::unordered_set<image_t> images;
  size_t begin = 0;
  for (size_t i = 0; i < tasks.size(); ++i) {
    const size_t extra = (images.count(tasks[i].id1) == 0) + (images.count(tasks[i].id2) == 0);
    if (i > begin && images.size() + extra > static_cast<size_t>(max_images)) {
      blocks.emplace_back(begin, i);
      images.clear();
      begin = i;
    }
    images.insert(tasks[i].id1);
    images.insert(tasks[i].id2);
  }
  if (begin < tasks.size()) blocks.emplace_back(begin, tasks.size());
  return blocks;
}

TwoViewGeometryRecord Verify(const Camera& camera1, const Camera& camera2, const std::vector<Keypoint>& keypoints1,
                             const std::vector<Keypoint>& keypoints2, const std::vector<FeatureMatch>& matches,
                             const TwoViewOptions& options) {
  TwoViewGeometryRecord record;
  record.config = TwoViewConfig::kDegenerate;
  if (static_cast<int>(matches.size()) < options.min_num_inliers) return record;
  std::vector<Eigen::Vector2d> points1, points2;
  points1.reserve(matches.size());
  points2.reserve(matches.size());
  for (const FeatureMatch& m : matches) {
    PSFM_CHECK(m.idx1 < keypoints1.size() && m.idx2 < keypoints2.size());
    points1.emplace_back(keypoints1[m.idx1].x, keypoints1[m.idx1].y);
    points2.emplace_back(keypoints2[m.idx2].x, keypoints2[m.idx2].y);
  }
  const TwoViewGeometry geometry = VerifyTwoView(camera1, camera2, points1, points2, options);
  record.config = geometry.config;
  record.E = geometry.E;
  record.F = geometry.F;
  record.H = geometry.H;
  const bool valid = geometry.config != TwoViewConfig::kUndefined && geometry.config != TwoViewConfig::kDegenerate &&
                     static_cast<int>(geometry.inliers.size()) >= options.min_num_inliers;
  if (!valid) {
    record.config = TwoViewConfig::kDegenerate;
    return record;
  }
  record.inliers.reserve(geometry.inliers.size());
  for (int i : geometry.inliers) record.inliers.push_back(matches[static_cast<size_t>(i)]);
  return record;
}

// The geometry guided matching follows: F of E for calibrated configurations, F, or H (planar).
bool GuidedGeometryOf(const Camera& camera1, const Camera& camera2, const TwoViewGeometryRecord& record,
                      GuidedGeometry* geometry) {
  const bool has_e = !record.E.isZero(), has_f = !record.F.isZero();
  switch (record.config) {
    case TwoViewConfig::kCalibrated:
    case TwoViewConfig::kPlanarOrPanoramic:
    case TwoViewConfig::kUncalibrated:
      if (!has_e && !has_f) return false;
      geometry->F = has_e && record.config != TwoViewConfig::kUncalibrated
                        ? FundamentalFromEssential(camera1, camera2, record.E)
                        : record.F;
      return true;
    case TwoViewConfig::kPlanar:
      geometry->use_homography = true;
      geometry->H = record.H;
      return !record.H.isZero();
    default:
      return false;
  }
}

// Replaces a verified record's inliers by the guided matches, keeping every earlier inlier whose
// two features the guided matches do not use (sorted by idx1).
void GuideInliers(const Camera& camera1, const Camera& camera2, const std::vector<Eigen::Vector2d>& points1,
                  const Descriptors& descriptors1, const std::vector<Eigen::Vector2d>& points2,
                  const Descriptors& descriptors2, const MatchingOptions& options, TwoViewGeometryRecord* record) {
  GuidedGeometry geometry;
  if (record->inliers.empty() || !GuidedGeometryOf(camera1, camera2, *record, &geometry)) return;
  GuidedMatchingOptions guided;
  guided.max_error_px = options.verification.max_error_px;
  guided.max_ratio = options.matching.max_ratio;
  guided.max_distance = options.matching.max_distance;
  guided.cross_check = options.matching.cross_check;
  std::vector<FeatureMatch> matches = GuidedMatches(points1, descriptors1, points2, descriptors2, geometry, guided);
  std::unordered_set<point2D_t> used1, used2;
  for (const FeatureMatch& m : matches) used1.insert(m.idx1), used2.insert(m.idx2);
  for (const FeatureMatch& m : record->inliers)
    if (used1.count(m.idx1) == 0 && used2.count(m.idx2) == 0) matches.push_back(m);
  std::sort(matches.begin(), matches.end(),
            [](const FeatureMatch& a, const FeatureMatch& b) { return a.idx1 < b.idx1; });
  record->inliers = std::move(matches);
}

// Undistorted pixel of every keypoint (the frame of F and H).
std::vector<Eigen::Vector2d> UndistortedKeypoints(const Camera& camera, const std::vector<Keypoint>& keypoints) {
  std::vector<Eigen::Vector2d> pixels;
  pixels.reserve(keypoints.size());
  for (const Keypoint& k : keypoints) pixels.emplace_back(k.x, k.y);
  return UndistortedPixels(camera, pixels);
}

// Normalises, deduplicates and validates the input pairs; drops the already verified ones.
std::vector<PairTask> PlanTasks(const Database& database, const std::vector<std::pair<image_t, image_t>>& pairs,
                                MatchingSummary* summary) {
  std::set<std::pair<image_t, image_t>> unique;
  std::unordered_set<image_t> ids;
  for (const ImageRecord& image : database.ReadAllImages()) ids.insert(image.image_id);
  for (auto [a, b] : pairs) {
    if (a == b) throw InputError("pair list: image id " + std::to_string(a) + " is paired with itself");
    for (image_t id : {a, b})
      if (ids.count(id) == 0)
        throw InputError("pair list: image id " + std::to_string(id) + " is not in database " + database.path());
    unique.emplace(std::min(a, b), std::max(a, b));
  }
  summary->num_pairs_requested = unique.size();
  const std::vector<image_pair_t> verified = database.ReadTwoViewGeometryPairIds();
  const std::vector<image_pair_t> matched = database.ReadMatchedPairIds();
  const std::unordered_set<image_pair_t> verified_set(verified.begin(), verified.end());
  const std::unordered_set<image_pair_t> matched_set(matched.begin(), matched.end());
  std::vector<PairTask> tasks;
  for (auto [a, b] : unique) {
    const image_pair_t pair_id = PairId(a, b);
    if (verified_set.count(pair_id) > 0) {
      ++summary->num_pairs_skipped;
      continue;
    }
    PairTask task;
    task.id1 = a;
    task.id2 = b;
    task.matched = matched_set.count(pair_id) == 0;
    tasks.push_back(std::move(task));
  }
  return tasks;
}

}  // namespace

MatchingSummary MatchAndVerifyPairs(const Database& db, const std::vector<std::pair<image_t, image_t>>& pairs,
                                    const MatchingOptions& options, const VerifiedPairSink& sink,
                                    const ProgressCallback& progress) {
  const Database* database = &db;
  options.Check();
  PSFM_CHECK(sink != nullptr);
  Timer timer;
  MatchingSummary summary;
  std::vector<PairTask> tasks = PlanTasks(*database, pairs, &summary);
  std::map<camera_t, Camera> cameras;
  for (const Camera& c : database->ReadAllCameras()) cameras[c.camera_id] = c;
  std::map<image_t, camera_t> camera_of;
  for (const ImageRecord& image : database->ReadAllImages()) camera_of[image.image_id] = image.camera_id;
  const int threads = ResolveThreads(options.num_threads);
  std::atomic<size_t> done{0};
  // Per-task times, summed after each block (no locking).
  std::vector<double> match_seconds(tasks.size(), 0.0), verify_seconds(tasks.size(), 0.0),
      guided_seconds(tasks.size(), 0.0);
  if (!tasks.empty()) ReportProgress(progress, "match", 0, tasks.size());

  for (const auto& [begin, end] : MakeBlocks(tasks, options.max_images_per_block)) {
    // Load the block's features on this thread (the database is single-threaded).
    std::vector<image_t> block_images;
    std::set<image_t> need_descriptors;
    for (size_t t = begin; t < end; ++t) {
      block_images.push_back(tasks[t].id1);
      block_images.push_back(tasks[t].id2);
      if (tasks[t].matched || options.guided_matching) need_descriptors.insert({tasks[t].id1, tasks[t].id2});
      if (!tasks[t].matched) tasks[t].matches = database->ReadMatches(tasks[t].id1, tasks[t].id2);
    }
    std::sort(block_images.begin(), block_images.end());
    block_images.erase(std::unique(block_images.begin(), block_images.end()), block_images.end());
    std::map<image_t, std::vector<Keypoint>> keypoints;
    std::map<image_t, Descriptors> descriptors;
    for (image_t id : block_images) keypoints[id] = database->ReadKeypoints(id);
    for (image_t id : need_descriptors) descriptors[id] = database->ReadDescriptors(id);
    std::map<image_t, std::vector<Eigen::Vector2d>> undistorted;
    if (options.guided_matching)
      for (image_t id : block_images) undistorted[id] = UndistortedKeypoints(cameras.at(camera_of.at(id)), keypoints.at(id));
    // k-d trees per image, in parallel (each tree seeded by its image id).
    const std::vector<image_t> index_images(need_descriptors.begin(), need_descriptors.end());
    std::vector<std::unique_ptr<FeatureIndex>> indices(index_images.size());
    std::vector<double> index_seconds(index_images.size(), 0.0);
    ParallelFor(0, index_images.size(), threads, [&](size_t i) {
      const Timer index_timer;
      indices[i] = std::make_unique<FeatureIndex>(descriptors.at(index_images[i]), options.matching, index_images[i]);
      index_seconds[i] = index_timer.ElapsedSeconds();
    });
    for (double s : index_seconds) summary.matching_seconds += s;
    std::map<image_t, const FeatureIndex*> index_of;
    for (size_t i = 0; i < index_images.size(); ++i) index_of[index_images[i]] = indices[i].get();
    if (!options.guided_matching) descriptors.clear();
    // Match and verify the block's pairs in parallel; each writes only its own task.
    ParallelFor(begin, end, threads, [&](size_t t) {
      PairTask& task = tasks[t];
      const Timer match_timer;
      if (task.matched) task.matches = MatchFeatures(*index_of.at(task.id1), *index_of.at(task.id2), options.matching);
      match_seconds[t] = match_timer.ElapsedSeconds();
      const Timer verify_timer;
      TwoViewOptions verification = options.verification;
      verification.seed = DeriveSeed(options.verification.seed, PairId(task.id1, task.id2));
      const Camera& camera1 = cameras.at(camera_of.at(task.id1));
      const Camera& camera2 = cameras.at(camera_of.at(task.id2));
      task.geometry = Verify(camera1, camera2, keypoints.at(task.id1), keypoints.at(task.id2), task.matches,
                             verification);
      const Timer guided_timer;
      if (options.guided_matching)
        GuideInliers(camera1, camera2, undistorted.at(task.id1), descriptors.at(task.id1), undistorted.at(task.id2),
                     descriptors.at(task.id2), options, &task.geometry);
      guided_seconds[t] = guided_timer.ElapsedSeconds();
      verify_seconds[t] = verify_timer.ElapsedSeconds();
      ReportProgress(progress, "match", ++done, tasks.size());
    });
    std::vector<VerifiedPair> block;
    block.reserve(end - begin);
    for (size_t t = begin; t < end; ++t) {
      PairTask& task = tasks[t];
      summary.num_pairs_matched += task.matched ? 1 : 0;
      summary.num_matches += task.matches.size();
      summary.num_inliers += task.geometry.inliers.size();
      summary.num_pairs_verified += task.geometry.inliers.empty() ? 0 : 1;
      summary.matching_seconds += match_seconds[t];
      summary.verification_seconds += verify_seconds[t];
      summary.guided_seconds += guided_seconds[t];
      block.push_back(std::move(task));  // the task's memory goes with the block
    }
    sink(&block);
  }
  summary.seconds = timer.ElapsedSeconds();
  summary.peak_memory_bytes = PeakMemoryBytes();
  return summary;
}

void WriteVerifiedPairs(Database* database, const std::vector<VerifiedPair>& pairs) {
  PSFM_CHECK(database != nullptr);
  DatabaseTransaction transaction(database);
  for (const VerifiedPair& pair : pairs) {
    if (pair.matched) database->WriteMatches(pair.id1, pair.id2, pair.matches);
    database->WriteTwoViewGeometry(pair.id1, pair.id2, pair.geometry);
  }
  transaction.Commit();
}

MatchingSummary MatchAndVerifyPairs(Database* database, const std::vector<std::pair<image_t, image_t>>& pairs,
                                    const MatchingOptions& options, const ProgressCallback& progress) {
  PSFM_CHECK(database != nullptr);
  // One transaction per block, as the block is done.
  return MatchAndVerifyPairs(
      *database, pairs, options, [database](std::vector<VerifiedPair>* block) { WriteVerifiedPairs(database, *block); },
      progress);
}

}  // namespace psfm
