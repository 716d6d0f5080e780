#include "parallel/prepare_steps.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <set>
#include <unordered_set>

#include "core/check.h"
#include "core/timer.h"
#include "retrieval/gps_pairs.h"
#include "retrieval/pair_selection.h"

namespace psfm {
namespace {

namespace fs = std::filesystem;

std::string ShardPath(const std::string& output_dir, const char* kind, size_t index) {
  char name[32];
  std::snprintf(name, sizeof(name), "%05zu.shard", index);
  return (fs::path(output_dir) / "shards" / kind / name).string();
}

void RequireShards(const std::string& output_dir, const char* kind, size_t num_shards) {
  std::vector<std::string> missing;
  for (size_t i = 0; i < num_shards; ++i)
    if (!fs::exists(ShardPath(output_dir, kind, i))) missing.push_back(fs::path(ShardPath(output_dir, kind, i)).filename());
  if (missing.empty()) return;
  std::string list;
  for (size_t i = 0; i < missing.size() && i < 10; ++i) list += (i ? ", " : "") + missing[i];
  throw InputError(std::to_string(missing.size()) + " of " + std::to_string(num_shards) + " " + kind +
                   " shard(s) missing under " + (fs::path(output_dir) / "shards" / kind).string() + " (" + list +
                   (missing.size() > 10 ? ", ..." : "") + "): nothing is imported from partial results");
}

std::string Seconds(double s) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.1f s", s);
  return buffer;
}

// Wall time and peak memory of a stage's shards, accumulated as they are gathered.
struct ShardTotals {
  double longest = 0, total = 0;
  size_t peak = 0;
  void Add(const ShardInfo& info) {
    longest = std::max(longest, info.seconds);
    total += info.seconds;
    peak = std::max(peak, info.peak_memory_bytes);
  }
  // The stage's time (the longest shard plus the gather) and peak memory, and the summary tail.
  std::string Fill(size_t num_shards, double gather, StageRecord* record) const {
    record->time_s = longest + gather;
    record->peak_memory_bytes = std::max(peak, PeakMemoryBytes());
    return std::to_string(num_shards) + " shards: longest " + Seconds(longest) + ", all " + Seconds(total) +
           ", gather " + Seconds(gather);
  }
};

}  // namespace

std::pair<size_t, size_t> ShardSlice(size_t n, size_t num_shards, size_t index) {
  PSFM_CHECK(num_shards > 0 && index < num_shards);
  return {index * n / num_shards, (index + 1) * n / num_shards};
}

std::string ExtractShardPath(const std::string& output_dir, size_t index) {
  return ShardPath(output_dir, "extract", index);
}
std::string MatchShardPath(const std::string& output_dir, size_t index) { return ShardPath(output_dir, "match", index); }
std::string PairsPath(const std::string& output_dir) { return (fs::path(output_dir) / "shards" / "pairs.txt").string(); }

ShardInfo RunExtractShard(const PipelineOptions& o, const std::vector<std::string>& names, size_t index,
                          const ProgressCallback& progress) {
  const Timer timer;
  ResetPeakMemory();
  ExtractionOptions extraction = o.extraction;
  extraction.num_threads = o.num_threads;
  const std::vector<DescribedImage> images = DescribeImages(o.image_dir, names, extraction, progress);
  const std::string path = ExtractShardPath(o.output_dir, index);
  fs::create_directories(fs::path(path).parent_path());
  ShardInfo info{timer.ElapsedSeconds(), PeakMemoryBytes()};
  WriteExtractionShard(path, images, info);
  return info;
}

StageRecord GatherExtractShards(const PipelineOptions& o, Database* database, size_t num_shards,
                                std::vector<std::string>* warnings) {
  const Timer timer;
  ResetPeakMemory();
  RequireShards(o.output_dir, "extract", num_shards);
  ExtractionOptions extraction = o.extraction;
  ExtractionWriter writer(database, extraction);
  ExtractionSummary ex;
  ShardTotals shards;
  for (size_t i = 0; i < num_shards; ++i) {
    ShardInfo info;
    std::vector<DescribedImage> images = ReadExtractionShard(ExtractShardPath(o.output_dir, i), &info);
    shards.Add(info);
    ex.num_files += images.size();
    for (DescribedImage& image : images) writer.Write(image, &ex);
  }
  for (const std::string& w : ex.warnings) warnings->push_back(w);
  StageRecord record;
  record.name = "extract";
  const std::string shard_summary = shards.Fill(num_shards, timer.ElapsedSeconds(), &record);
  record.summary = std::to_string(ex.num_extracted) + " extracted, " + std::to_string(ex.num_already_done) +
                   " already in the database, " + std::to_string(ex.failed.size()) + " failed" +
                   (ex.warnings.empty() ? "" : "; " + std::to_string(ex.warnings.size()) +
                                                   " camera(s) with the default focal length 1.2 x max side") +
                   "; " + shard_summary;
  return record;
}

ImagePairList SelectPipelinePairs(const PipelineOptions& o, const Database& db, const ProgressCallback& progress,
                                  std::string* summary) {
  RetrievalOptions retrieval = o.retrieval;
  retrieval.num_threads = o.num_threads;
  RetrievalReport rr = SelectRetrievalPairs(db, nullptr, retrieval, o.auto_tree, progress);
  std::string pair_summary = std::to_string(rr.pairs.size()) + " pairs by vocabulary-tree retrieval";
  if (o.gps_pairs && CountImagesWithGps(db) >= 2) {  // retrieval + GPS neighbours ("both")
    GpsPairOptions gps_pair = o.gps_pair;
    gps_pair.num_threads = o.num_threads;
    const GpsPairReport gr = SelectGpsPairs(db, gps_pair);
    const size_t before = rr.pairs.size();
    rr.pairs.insert(rr.pairs.end(), gr.pairs.begin(), gr.pairs.end());
    NormalizePairs(&rr.pairs);
    pair_summary += " + " + std::to_string(gr.pairs.size()) + " GPS neighbour pairs (" +
                    std::to_string(gr.num_images_with_gps) + " images with GPS) = " + std::to_string(rr.pairs.size()) +
                    " (" + std::to_string(rr.pairs.size() - before) + " added by GPS)";
  }
  if (summary != nullptr) *summary = pair_summary;
  return rr.pairs;
}

ImagePairList ReadSortedPairs(const std::string& output_dir, const Database& database) {
  const ImagePairList read = ReadImagePairsFile(PairsPath(output_dir), database);
  std::set<std::pair<image_t, image_t>> unique;
  for (auto [a, b] : read) unique.emplace(std::min(a, b), std::max(a, b));
  return ImagePairList(unique.begin(), unique.end());
}

ShardInfo RunMatchShard(const PipelineOptions& o, const Database& database, const ImagePairList& pairs, size_t index,
                        const ProgressCallback& progress) {
  const Timer timer;
  ResetPeakMemory();
  MatchingOptions matching = o.matching;
  matching.num_threads = o.num_threads;
  std::vector<VerifiedPair> results;
  MatchAndVerifyPairs(
      database, pairs, matching,
      [&results](std::vector<VerifiedPair>* block) {
        for (VerifiedPair& p : *block) results.push_back(std::move(p));
      },
      progress);
  const std::string path = MatchShardPath(o.output_dir, index);
  fs::create_directories(fs::path(path).parent_path());
  ShardInfo info{timer.ElapsedSeconds(), PeakMemoryBytes()};
  WriteMatchShard(path, results, info);
  return info;
}

StageRecord GatherMatchShards(const PipelineOptions& o, Database* database, size_t num_shards) {
  const Timer timer;
  ResetPeakMemory();
  RequireShards(o.output_dir, "match", num_shards);
  const std::vector<image_pair_t> verified = database->ReadTwoViewGeometryPairIds();
  const std::unordered_set<image_pair_t> already(verified.begin(), verified.end());
  ShardTotals shards;
  size_t num_verified = 0, num_skipped = 0;
  for (size_t i = 0; i < num_shards; ++i) {
    ShardInfo info;
    std::vector<VerifiedPair> pairs = ReadMatchShard(MatchShardPath(o.output_dir, i), &info);
    shards.Add(info);
    const size_t before = pairs.size();
    pairs.erase(std::remove_if(pairs.begin(), pairs.end(),
                               [&](const VerifiedPair& p) { return already.count(PairId(p.id1, p.id2)) > 0; }),
                pairs.end());
    num_skipped += before - pairs.size();
    for (const VerifiedPair& p : pairs) num_verified += p.geometry.inliers.empty() ? 0 : 1;
    WriteVerifiedPairs(database, pairs);
  }
  StageRecord record;
  record.name = "match";
  const std::string shard_summary = shards.Fill(num_shards, timer.ElapsedSeconds(), &record);
  record.summary = std::to_string(num_verified) + " verified pairs, " + std::to_string(num_skipped) +
                   " already verified; " + shard_summary;
  return record;
}

}  // namespace psfm
